#!/usr/bin/env python3
"""How the team's cost grows with its size, on one host.

    scripts/scaling.py [--bin target/release] [--sizes 16,32,64,128,256] [--steps 200]
                       [--repeats 3] [--out docs/scaling.json] [--plot docs/img]
                       [--link-all]

Runs `launch` (gnn, the shipped bundle, seed 1, memory sampling off) at every size, the sizes
of one repeat in turn so that all see the same machine load, and takes per size the medians
over the repeats of: start-up (launcher start -> step 0's observations published), team step
p50/p99, decision p50/p99, actions missed after step 0, and neighbour messages past their
hop deadline, first contacts apart (a pair's first message, sent on a link opened on the
spot, may miss once).

Prints a markdown table and writes every run to --out as JSON. With --plot, a figure of
the medians against N on log-log axes with a linear reference line (SVG and PNG in the
given folder, needs matplotlib).
"""
import argparse, json, os, statistics, subprocess, sys, tempfile

SEED = 1
FIGURES = (("startup_ms", "start-up (ms)"), ("team_p50", "team step p50 (us)"),
           ("team_p99", "team step p99 (us)"), ("decision_p50", "decision p50 (us)"),
           ("decision_p99", "decision p99 (us)"))


def launch(bin_dir, tmp, robots, steps, extra):
    report = os.path.join(tmp, "report.json")
    cmd = [os.path.join(bin_dir, "launch"), "--robots", str(robots), "--steps", str(steps),
           "--seed", str(SEED), "--memory-sample-ms", "0", "--report", report, *extra]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        errors = [l for l in out.stderr.splitlines() if l.split(":")[0] in
                  ("launch", "world-sim", "robot-node")]
        sys.exit(f"{' '.join(cmd)} failed ({out.returncode}):\n" + "\n".join(errors[:20]))
    r = json.load(open(report))
    return {
        "startup_ms": r["startup_ms"],
        "team_p50": r["team_step_latency_us"]["p50"],
        "team_p99": r["team_step_latency_us"]["p99"],
        "decision_p50": r["decision_latency_us"]["p50"],
        "decision_p99": r["decision_latency_us"]["p99"],
        "missed_actions_after_step_0": r["clean_part"]["missed_actions"],
        "missed_neighbour_messages": r["clean_part"]["missed_neighbour_messages"],
        "first_contact_misses": r["first_contact_misses"],
        "coverage_ratio": r["coverage_ratio"],
        "steps": r["steps"],
    }


def plot(rows, folder):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullLocator, ScalarFormatter

    sizes = [r["robots"] for r in rows]
    fig, axes = plt.subplots(1, len(FIGURES), figsize=(4 * len(FIGURES), 3.6))
    for ax, (key, label) in zip(axes, FIGURES):
        values = [r[key] for r in rows]
        ax.loglog(sizes, values, "o-", label="measured (median)")
        # Linear growth through the smallest team: what a cost proportional to N would be.
        ax.loglog(sizes, [values[0] * n / sizes[0] for n in sizes], "--", color="grey",
                  label="linear in N")
        ax.set_xlabel("robots N")
        ax.set_title(label, fontsize=10)
        ax.xaxis.set_major_locator(FixedLocator(sizes))
        ax.xaxis.set_minor_locator(NullLocator())
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(folder, exist_ok=True)
    for ext in ("svg", "png"):
        path = os.path.join(folder, f"scaling.{ext}")
        fig.savefig(path, dpi=120)
        print(f"wrote {path}", file=sys.stderr)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", default="target/release")
    parser.add_argument("--sizes", default="16,32,64,128,256")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default="docs/scaling.json")
    parser.add_argument("--plot", metavar="FOLDER")
    parser.add_argument("--link-all", action="store_true",
                        help="every robot links to every teammate before step 0")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    runs = {n: [] for n in sizes}
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(args.repeats):
            for n in sizes:
                print(f"repeat {repeat + 1}/{args.repeats}: N = {n}", file=sys.stderr)
                extra = ["--link-all"] if args.link_all else []
                runs[n].append(launch(args.bin, tmp, n, args.steps, extra))
    rows = []
    for n, rs in runs.items():
        row = {"robots": n, "runs": rs}
        for key in rs[0]:
            row[key] = statistics.median(r[key] for r in rs)
        rows.append(row)
    print(f"\n| N | start-up (ms) | team step p50 / p99 (us) | decision p50 / p99 (us) "
          f"| missed actions after step 0 | neighbour messages past deadline "
          f"| first-contact misses | coverage |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['robots']} | {r['startup_ms']:.0f} | {r['team_p50']:.0f} / {r['team_p99']:.0f} "
              f"| {r['decision_p50']:.0f} / {r['decision_p99']:.0f} "
              f"| {r['missed_actions_after_step_0']:.0f} | {r['missed_neighbour_messages']:.0f} "
              f"| {r['first_contact_misses']:.0f} | {r['coverage_ratio']:.3f} |")
    by_n = {r["robots"]: r for r in rows}
    if 64 in by_n and 256 in by_n:
        for key in ("team_p50", "team_p99", "startup_ms"):
            print(f"{key}: N = 256 / N = 64 = {by_n[256][key] / by_n[64][key]:.2f} (linear: 4)")
    with open(args.out, "w") as f:
        json.dump({"steps": args.steps, "seed": SEED, "repeats": args.repeats,
                   "link_all": args.link_all, "rows": rows},
                  f, indent=1)
    if args.plot:
        plot(rows, args.plot)


if __name__ == "__main__":
    main()
