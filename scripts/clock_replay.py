#!/usr/bin/env python3
"""One late robot on a fast team clock: does the team still play the recorded actions?

    scripts/clock_replay.py [--bin target/release] [--robots 8] [--steps 60]
                            [--period-ms 20] [--runs 20] [--seed 1]

Records an episode of --robots GNN robots with world-sim and their sensor logs, then
replays the logs on the team clock at --period-ms, --runs times. Per replay it counts the
steps whose actions are the recorded ones and the actions that missed their step, and
prints one line per run and the total. A robot that falls behind skips its slot; its
neighbours must not wait past their own slot for it (`Neighbourhood::with_team_clock`).
"""
import argparse, json, os, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def launch(bin_dir, *args):
    cmd = [os.path.join(bin_dir, "launch"), *map(str, args)]
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {done.stderr}")


def actions(record):
    with open(record) as f:
        return {line["step"]: line["actions"] for line in map(json.loads, f)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    parser.add_argument("--robots", type=int, default=8)
    parser.add_argument("--steps", type=int, default=60)
    parser.add_argument("--period-ms", type=int, default=20)
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        logs = os.path.join(scratch, "logs")
        recorded = os.path.join(scratch, "recorded.jsonl")
        launch(args.bin, "--robots", args.robots, "--steps", args.steps, "--seed", args.seed,
               "--record-sensors", logs, "--record", recorded, "--run", "clock-rec")
        expected = actions(recorded)
        exact_runs, missed_total = 0, 0
        for run in range(args.runs):
            replayed = os.path.join(scratch, f"replayed-{run}.jsonl")
            report = os.path.join(scratch, f"report-{run}.json")
            launch(args.bin, "--replay-sensors", logs, "--period-ms", args.period_ms,
                   "--record", replayed, "--report", report, "--run", f"clock-{run}")
            got = actions(replayed)
            same = sum(1 for step, a in expected.items() if got.get(step) == a)
            with open(replayed) as f:
                missing = {l["step"]: l["missing"] for l in map(json.loads, f) if l["missing"]}
            with open(report) as f:
                missed = json.load(f)["missed_actions"]
            missed_total += missed
            exact_runs += same == len(expected)
            print(f"run {run + 1:2}: {same} of {len(expected)} steps with the recorded "
                  f"actions, {missed} actions missed" + (f" (step: robots {missing})" if missing else ""))
        print(f"{exact_runs} of {args.runs} runs with the recorded actions on every step; "
              f"{missed_total} actions missed in all")


if __name__ == "__main__":
    main()
