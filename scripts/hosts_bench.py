#!/usr/bin/env python3
"""The team over hosts, measured: transports side by side, and coverage under link faults.

    scripts/hosts_bench.py [--bin target/release] [--repeats 3] [--out docs/hosts-bench.json]

Part 1, transports: `launch` (gnn, shipped bundle, 200 steps, seed 1, memory sampling off) at
N = 10, 20, 50 on one host (iceoryx2 only), on 2 simulated hosts, and with every robot on its
own host; the runs of one repeat alternate between the three so that all see the same machine
load. Per configuration: the medians over the repeats of decision p50/p90/p99, team step
p50/p99, the messages over each transport and the zenoh payload bytes per robot per step, and
the coverage ratio (which must be the same on every transport: the decisions are).

Part 2, faults: N = 20 with every robot on its own host (every robot-to-robot link crosses the
network), link loss 0, 5, 20, 50 % and added delay 0, 5, 20 ms, against the random policy on
the same episode. Coverage ratio per setting; with `--plot`, a figure (SVG and PNG, needs
matplotlib) in docs/img/.

Prints markdown tables and writes every figure to --out as JSON.
"""
import argparse, json, os, statistics, subprocess, sys, tempfile

STEPS = 200
SEED = 1


def launch(bin_dir, tmp, robots, hosts, policy="gnn", extra=(), seed=SEED):
    report = os.path.join(tmp, "report.json")
    cmd = [os.path.join(bin_dir, "launch"), "--robots", str(robots), "--hosts", str(hosts),
           "--steps", str(STEPS), "--seed", str(seed), "--policy", policy,
           "--memory-sample-ms", "0", "--report", report, *extra]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr[-3000:]}")
    r = json.load(open(report))
    m = r["messages"]
    per_robot_step = robots * r["steps"]
    return {
        "decision_p50": r["decision_latency_us"]["p50"],
        "decision_p90": r["decision_latency_us"]["p90"],
        "decision_p99": r["decision_latency_us"]["p99"],
        "team_p50": r["team_step_latency_us"]["p50"],
        "team_p99": r["team_step_latency_us"]["p99"],
        "iceoryx2_sent": m["iceoryx2_sent"],
        "zenoh_sent": m["zenoh_sent"],
        "zenoh_dropped": m["zenoh_dropped"],
        "zenoh_bytes_per_robot_step": m.get("zenoh_bytes", 0) / per_robot_step,
        "coverage_ratio": r["coverage_ratio"],
        "missed_actions": r["missed_actions"],
        "missed_neighbour_messages": r["missed_neighbour_messages"],
        "transport": r["transport"],
    }


def median_of(runs):
    out = {}
    for key, value in runs[0].items():
        if isinstance(value, (int, float)):
            out[key] = statistics.median(run[key] for run in runs)
        else:
            out[key] = value
    return out


def transports(bin_dir, tmp, repeats):
    configs = [(n, h) for n in (10, 20, 50) for h in (1, 2, n)]
    runs = {c: [] for c in configs}
    for repeat in range(repeats):
        for n, h in configs:
            print(f"repeat {repeat + 1}/{repeats}: N = {n}, hosts = {h}", file=sys.stderr)
            runs[(n, h)].append(launch(bin_dir, tmp, n, h))
    rows = []
    for (n, h), rs in runs.items():
        row = median_of(rs)
        row.update(robots=n, hosts=h,
                   coverage_ratios=sorted({r["coverage_ratio"] for r in rs}))
        rows.append(row)
    print("\n| N | hosts | transport | decision p50 / p90 / p99 (us) | team step p50 / p99 (us) "
          "| iceoryx2 msgs | zenoh msgs | zenoh bytes / robot / step | coverage | missed |")
    print("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['robots']} | {r['hosts']} | {r['transport']} "
              f"| {r['decision_p50']:.0f} / {r['decision_p90']:.0f} / {r['decision_p99']:.0f} "
              f"| {r['team_p50']:.0f} / {r['team_p99']:.0f} | {r['iceoryx2_sent']:.0f} "
              f"| {r['zenoh_sent']:.0f} | {r['zenoh_bytes_per_robot_step']:.0f} "
              f"| {r['coverage_ratio']:.4f} | {r['missed_actions']:.0f} |")
    return rows


FAULT_SEEDS = (1, 2, 3)


def over_seeds(bin_dir, tmp, robots, policy="gnn", extra=()):
    """The mean coverage ratio over FAULT_SEEDS, and the medians of the rest."""
    runs = [launch(bin_dir, tmp, robots, robots, policy, extra, seed) for seed in FAULT_SEEDS]
    row = median_of(runs)
    row["coverage_ratio"] = statistics.mean(r["coverage_ratio"] for r in runs)
    row["coverage_ratios"] = [r["coverage_ratio"] for r in runs]
    return row


def faults(bin_dir, tmp):
    n = 20
    settings = [("loss", p, ["--link-loss", str(p)]) for p in (0.0, 0.05, 0.2, 0.5)]
    settings += [("delay_ms", d, ["--link-delay-ms", str(d)]) for d in (5, 20)]
    rows = []
    for kind, value, extra in settings:
        print(f"faults: {kind} = {value}", file=sys.stderr)
        r = over_seeds(bin_dir, tmp, n, extra=extra if value else ())
        rows.append({"kind": kind, "value": value, **r})
    random = over_seeds(bin_dir, tmp, n, policy="random")
    print(f"\n| fault (N = 20, every robot its own host, seeds {FAULT_SEEDS}) | coverage ratio "
          "(mean) | per seed | neighbour messages dropped | missed at the hop deadline "
          "| decision p50 / p90 (us) |")
    print("|---|---:|---|---:|---:|---:|")
    for r in rows + [{"kind": "random", **random}]:
        label = {"loss": lambda: f"loss {r['value'] * 100:.0f} %",
                 "delay_ms": lambda: f"delay {r['value']} ms",
                 "random": lambda: "random policy, no fault"}[r["kind"]]()
        seeds = ", ".join(f"{c:.3f}" for c in r["coverage_ratios"])
        print(f"| {label} | {r['coverage_ratio']:.3f} | {seeds} | {r['zenoh_dropped']:.0f} "
              f"| {r['missed_neighbour_messages']:.0f} | {r['decision_p50']:.0f} / "
              f"{r['decision_p90']:.0f} |")
    return {"gnn": rows, "random": random}


def plot(fault_rows, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    loss = [r for r in fault_rows["gnn"] if r["kind"] == "loss"]
    delay = [fault_rows["gnn"][0]] + [r for r in fault_rows["gnn"] if r["kind"] == "delay_ms"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    a.plot([r["value"] * 100 for r in loss], [r["coverage_ratio"] for r in loss], "o-", label="gnn")
    b.plot([0 if r["kind"] == "loss" else r["value"] for r in delay],
           [r["coverage_ratio"] for r in delay], "o-", label="gnn")
    for ax in (a, b):
        ax.axhline(fault_rows["random"]["coverage_ratio"], color="gray", ls="--", label="random")
        ax.grid(alpha=0.3)
    a.set_xlabel("link loss between robots (%)")
    b.set_xlabel("added link delay (ms)")
    a.set_ylabel("coverage / centralized greedy")
    a.legend()
    fig.suptitle("N = 20, every robot its own host, 200 steps")
    fig.tight_layout()
    for ext in ("svg", "png"):
        path = os.path.join(out_dir, f"link-faults.{ext}")
        fig.savefig(path, dpi=120)
        print(path, file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="target/release")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="docs/hosts-bench.json")
    ap.add_argument("--plot", action="store_true", help="draw docs/img/link-faults.{svg,png}")
    ap.add_argument("--only", choices=["transports", "faults"])
    args = ap.parse_args()
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        if args.only in (None, "transports"):
            result["transports"] = transports(args.bin, tmp, args.repeats)
        if args.only in (None, "faults"):
            result["faults"] = faults(args.bin, tmp)
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1)
    if args.plot and "faults" in result:
        plot(result["faults"], "docs/img")


if __name__ == "__main__":
    main()
