#!/usr/bin/env python3
"""Runs two builds of the project side by side, alternating, and prints a markdown table.

    scripts/compare_builds.py --old OLD/target/release --new target/release [--repeats 3]

For each build: `launch` at N = 10 and N = 100 (gnn, shipped bundle, 200 steps, memory
sampling off), `world-sim compare` on the small teams, and `coordinator eval` at N = 20.
Latencies are the medians over the repeats of each run's p50; coverage figures must agree
exactly between builds (the script says so when they do not). Runs alternate old/new so
that both see the same machine load.
"""
import argparse, json, os, statistics, subprocess, sys, tempfile

def run(cmd, **kw):
    out = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr[-2000:]}")
    return out

def launch(bin_dir, robots, steps, tmp):
    report = os.path.join(tmp, f"r{robots}.json")
    run([os.path.join(bin_dir, "launch"), "--robots", str(robots), "--steps", str(steps),
         "--memory-sample-ms", "0", "--report", report])
    r = json.load(open(report))
    return {"decision_p50": r["decision_latency_us"]["p50"],
            "team_p50": r["team_step_latency_us"]["p50"],
            "compute_p50": r["compute_us"]["p50"],
            "covered": (r["covered"], r["greedy_covered"]),
            "missed": r["missed_actions"]}

def compare(bin_dir, planners, trials, tmp):
    out = os.path.join(tmp, "compare.json")
    run([os.path.join(bin_dir, "world-sim"), "compare", "--scenario", "paper", "--robots",
         "4,6,8,10", "--trials", str(trials), "--planners", planners, "--json", out])
    return json.load(open(out))

def evaluate(bin_dir, trials, tmp):
    out = os.path.join(tmp, "eval.json")
    run([os.path.join(bin_dir, "coordinator"), "eval", "--robots", "20", "--trials",
         str(trials), "--json", out])
    return json.load(open(out))

def coverage_rows(report):
    """(team size, planner) -> mean targets covered, from a compare or eval JSON report."""
    return {(r["robots"], {"opt": "optimum"}.get(r["planner"], r["planner"])): r["mean_covered"]
            for r in report["rows"]}

def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--old", required=True)
    ap.add_argument("--new", required=True)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--trials", type=int, default=200)
    a = ap.parse_args()
    builds = {"old": a.old, "new": a.new}
    lat = {(b, n): [] for b in builds for n in (10, 100)}
    cov = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.repeats):
            for n in (10, 100):
                for b, d in builds.items():
                    r = launch(d, n, a.steps, tmp)
                    lat[(b, n)].append(r)
                    cov.setdefault((b, n), set()).add(r["covered"])
        planners = {"old": "optimum,greedy,decent,myopic,random",
                    "new": "optimum,greedy,decent,myopic,random"}
        comp = {b: coverage_rows(compare(d, planners[b], a.trials, tmp)) for b, d in builds.items()}
        ev = {b: coverage_rows(evaluate(d, a.trials, tmp)) for b, d in builds.items()}
    print("| figure | old | new | new / old |\n|---|---:|---:|---:|")
    for n in (10, 100):
        for key, label in (("decision_p50", "decision p50 (us)"), ("team_p50", "team step p50 (us)"),
                           ("compute_p50", "compute p50 (us)")):
            o = statistics.median(r[key] for r in lat[("old", n)])
            w = statistics.median(r[key] for r in lat[("new", n)])
            print(f"| N = {n} {label}, median of {a.repeats} | {o:.1f} | {w:.1f} | {w / o:.2f} |")
        for b in builds:
            missed = sum(r["missed"] for r in lat[(b, n)])
            print(f"| N = {n} {b}: covered / greedy per run | {sorted(cov[(b, n)])} | missed actions {missed} | |")
    same = True
    for name, table in (("compare N = 4..10", comp), ("eval N = 20", ev)):
        keys = sorted(set(table["old"]) | set(table["new"]), key=str)
        for k in keys:
            o, w = table["old"].get(k), table["new"].get(k)
            flag = "" if o == w else " **differs**"
            same &= o == w
            print(f"| {name} {k[1]} N = {k[0]} covered | {o} | {w} |{flag} |")
    print("\ncoverage identical:" , same)

if __name__ == "__main__":
    main()
