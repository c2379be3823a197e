#!/usr/bin/env python3
"""A team's latency over many instances, not one.

    scripts/latency_by_seed.py [--bin target/release] [--robots 10] [--steps 200]
                               [--seeds 0-19] [--label NAME=ARGS ...]

Runs `launch` once per seed and setting (gnn with the shipped bundle unless a setting's
arguments say otherwise, memory sampling off), the settings of one seed in turn so that all
see the same machine load. Per run it prints the share of robot-steps with a neighbour in
range (those exchange with it), the decision p50 and the team step p50; per setting, the
decision p50 of every robot-step of every run pooled, the median of the runs' p50 and how
many runs are at or under --goal-us.

A run's decision p50 is a median of two populations (steps alone, steps with an exchange,
which differ tenfold on a host with fewer cores than robots), so it follows the instance's
share of steps with an exchange; one seed says little about the population.

    scripts/latency_by_seed.py --seeds 0-19 --label shipped= \\
        --label previous="--weights /tmp/prev.bundle"
"""
import argparse, json, os, statistics, subprocess, sys, tempfile


def seeds(text):
    first, _, last = text.partition("-")
    return range(int(first), int(last or first) + 1)


def run(bin_dir, robots, steps, seed, extra, tmp):
    record, report = os.path.join(tmp, "record.jsonl"), os.path.join(tmp, "report.json")
    cmd = [os.path.join(bin_dir, "launch"), "--robots", str(robots), "--steps", str(steps),
           "--seed", str(seed), "--memory-sample-ms", "0", "--record", record,
           "--report", report, *extra]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr[-2000:]}")
    steps_of_robots = [r for line in open(record) if line.strip()
                       for r in json.loads(line)["robots"]]
    r = json.load(open(report))
    return {
        "decisions_us": [s["decision_us"] for s in steps_of_robots],
        "with_neighbours": sum(s["neighbours"] > 0 for s in steps_of_robots) / len(steps_of_robots),
        "decision_p50": r["decision_latency_us"]["p50"],
        "team_p50": r["team_step_latency_us"]["p50"],
        "coverage_ratio": r["coverage_ratio"],
    }


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default="target/release")
    p.add_argument("--robots", type=int, default=10)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--seeds", type=seeds, default=seeds("0-19"), help="first-last, inclusive")
    p.add_argument("--goal-us", type=float, default=100.0)
    p.add_argument("--label", action="append", default=[], metavar="NAME=ARGS",
                   help="a setting: its name and the launch arguments it adds (repeatable)")
    a = p.parse_args()
    settings = [tuple(s.split("=", 1)) if "=" in s else (s, "") for s in a.label] or [("shipped", "")]
    runs = {name: [] for name, _ in settings}
    print("setting  seed  with neighbours  decision p50 (us)  team step p50 (us)  coverage")
    for seed in a.seeds:
        for name, extra in settings:
            with tempfile.TemporaryDirectory() as tmp:
                r = run(a.bin, a.robots, a.steps, seed, extra.split(), tmp)
            runs[name].append(r)
            print(f"{name:8} {seed:5} {100 * r['with_neighbours']:14.0f} % {r['decision_p50']:18.1f}"
                  f" {r['team_p50']:19.0f} {r['coverage_ratio']:9.3f}", flush=True)
    print(f"\nN = {a.robots}, {a.steps} steps, seeds {a.seeds.start}-{a.seeds.stop - 1}:")
    for name, rs in runs.items():
        pooled = statistics.median(d for r in rs for d in r["decisions_us"])
        p50s = [r["decision_p50"] for r in rs]
        under = sum(x <= a.goal_us for x in p50s)
        print(f"  {name}: decision p50 pooled {pooled:.1f} us, median of the runs' p50"
              f" {statistics.median(p50s):.1f} us, {under} of {len(rs)} runs <= {a.goal_us:g} us;"
              f" team step p50, median run {statistics.median(r['team_p50'] for r in rs):.0f} us")


if __name__ == "__main__":
    main()
