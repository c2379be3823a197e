#!/usr/bin/env python3
"""What serving the team live to Foxglove costs the team.

    scripts/live_view_cost.py [--bin target/release] [--robots 20] [--steps 300]
                              [--period-ms 0] [--repeats 3] [--out docs/live-view.json]

Runs `launch` (gnn, the shipped bundle, seed 1, a step every --period-ms or back to back,
memory sampling off) three
ways, the three of one repeat in turn so that all see the same machine load: without the live
view, with it and no client, and with it and a Foxglove WebSocket client subscribed to every
channel (`tests/python/foxglove_check.py live`, in the readers' virtual environment
`target/tmp/python-readers` that `cargo test` makes). Takes per way the medians over the
repeats of team step p50/p99 and decision p50/p99, and the steps the client received.

Prints a markdown table and writes every run to --out as JSON.
"""
import argparse, json, os, statistics, subprocess, sys, tempfile, threading

SEED = 1
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIENT = os.path.join(ROOT, "tests", "python", "foxglove_check.py")
PYTHON = os.path.join(ROOT, "target", "tmp", "python-readers", "bin", "python")
WAYS = ("off", "on, no client", "on, client watching")
MARK = "Foxglove live view on ws://"


def launch(bin_dir, tmp, robots, steps, period_ms, way):
    report = os.path.join(tmp, "report.json")
    cmd = [os.path.join(bin_dir, "launch"), "--robots", str(robots), "--steps", str(steps),
           "--seed", str(SEED), "--memory-sample-ms", "0", "--report", report]
    if period_ms > 0:
        cmd += ["--period-ms", str(period_ms)]
    if way != "off":
        cmd += ["--foxglove", "127.0.0.1:0"]
    run = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    client, lines = None, []

    def read_stderr():
        nonlocal client
        for line in run.stderr:
            lines.append(line)
            if MARK in line and way == "on, client watching":
                address = line.split(MARK, 1)[1].strip()
                client = subprocess.Popen([PYTHON, CLIENT, "live", address],
                                          stdout=subprocess.PIPE, text=True)

    reader = threading.Thread(target=read_stderr)
    reader.start()
    code = run.wait()
    reader.join()
    if code != 0:
        sys.exit(f"{' '.join(cmd)} failed ({code}):\n" + "".join(lines[-20:]))
    seen = json.loads(client.communicate()[0]) if client else None
    r = json.load(open(report))
    return {
        "team_p50": r["team_step_latency_us"]["p50"],
        "team_p99": r["team_step_latency_us"]["p99"],
        "decision_p50": r["decision_latency_us"]["p50"],
        "decision_p99": r["decision_latency_us"]["p99"],
        "missed_actions": r["missed_actions"],
        "steps": r["steps"],
        "client_scenes": len(seen["scene_steps"]) if seen else None,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    p.add_argument("--robots", type=int, default=20)
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--period-ms", type=int, default=0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--out", default=os.path.join(ROOT, "docs", "live-view.json"))
    args = p.parse_args()
    if not os.path.exists(PYTHON):
        sys.exit(f"no {PYTHON}: run `cargo test --workspace --test it -- foxglove::` once to make it")
    runs = {way: [] for way in WAYS}
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(args.repeats):
            for way in WAYS:
                r = launch(args.bin, tmp, args.robots, args.steps, args.period_ms, way)
                runs[way].append(r)
                print(f"repeat {repeat + 1}, {way}: {r}", file=sys.stderr)
    pace = f"every {args.period_ms} ms" if args.period_ms else "back to back"
    print(f"| live view (N = {args.robots}, {args.steps} steps {pace}) | team p50 (us) "
          "| team p99 (us) "
          "| decision p50 (us) | decision p99 (us) | scenes received |")
    print("|---|---:|---:|---:|---:|---:|")
    medians = {}
    for way in WAYS:
        m = {k: statistics.median(r[k] for r in runs[way])
             for k in ("team_p50", "team_p99", "decision_p50", "decision_p99")}
        scenes = [r["client_scenes"] for r in runs[way] if r["client_scenes"] is not None]
        m["client_scenes"] = statistics.median(scenes) if scenes else None
        medians[way] = m
        shown = "-" if m["client_scenes"] is None else f"{m['client_scenes']:.0f}"
        print(f"| {way} | {m['team_p50']:.0f} | {m['team_p99']:.0f} | {m['decision_p50']:.1f} "
              f"| {m['decision_p99']:.1f} | {shown} |")
    with open(args.out, "w") as f:
        json.dump({"robots": args.robots, "steps": args.steps, "period_ms": args.period_ms,
                   "seed": SEED, "runs": runs, "medians": medians}, f, indent=1)


if __name__ == "__main__":
    main()
