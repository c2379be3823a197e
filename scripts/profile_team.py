#!/usr/bin/env python3
"""Where a team's step goes on this machine: CPU per step and context switches per step.

    scripts/profile_team.py [--bin target/release] [--robots 256] [--steps 200]

Runs `launch` (gnn, the shipped bundle, seed 1) and, between two steps of the clean part
(a quarter and three quarters of the episode), reads every process of the run from /proc:
CPU time (user + system) and context switches (voluntary: a process that blocks on a wait,
involuntary: preempted). Prints, per step: world-sim's and the robots' CPU, the switches,
and the floor those switches put under a step on this machine's cores (switches per step
times the cost of one, measured here by a pipe ping-pong between two processes, divided by
the cores).
"""
import argparse, json, os, subprocess, sys, tempfile, time

TICK = os.sysconf("SC_CLK_TCK")


def processes(run):
    """pid -> (kind, cpu seconds, voluntary, involuntary switches) of run's processes: the
    launcher, world-sim and the robots."""
    found = {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            cmdline = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
            if run.encode() not in cmdline:
                continue
            stat = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
            status = dict(line.split(":", 1) for line in open(f"/proc/{pid}/status"))
        except (FileNotFoundError, ProcessLookupError):
            continue
        kind = ("robot" if b"__robot" in cmdline
                else "world-sim" if b"__world-sim" in cmdline else "launcher")
        cpu = (int(stat[11]) + int(stat[12])) / TICK  # utime, stime
        found[pid] = (kind, cpu, int(status["voluntary_ctxt_switches"]),
                      int(status["nonvoluntary_ctxt_switches"]))
    return found


def steps_recorded(record):
    try:
        return sum(1 for line in open(record) if line.endswith("\n"))
    except FileNotFoundError:
        return 0


def switch_cost_us(rounds=20000):
    """One context switch's cost: half a round trip of a byte between two processes."""
    a_r, a_w = os.pipe()
    b_r, b_w = os.pipe()
    if os.fork() == 0:
        for _ in range(rounds):
            os.read(a_r, 1)
            os.write(b_w, b"x")
        os._exit(0)
    start = time.perf_counter()
    for _ in range(rounds):
        os.write(a_w, b"x")
        os.read(b_r, 1)
    elapsed = time.perf_counter() - start
    os.wait()
    return elapsed / rounds / 2 * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", default="target/release")
    parser.add_argument("--robots", type=int, default=256)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    run = f"profile-{os.getpid()}"
    with tempfile.TemporaryDirectory() as tmp:
        record, report = os.path.join(tmp, "record.jsonl"), os.path.join(tmp, "report.json")
        launcher = subprocess.Popen(
            [os.path.join(args.bin, "launch"), "--robots", str(args.robots), "--steps",
             str(args.steps), "--seed", "1", "--memory-sample-ms", "0", "--run", run,
             "--record", record, "--report", report],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        marks = []
        for at in (args.steps // 4, 3 * args.steps // 4):
            while steps_recorded(record) < at:
                if launcher.poll() is not None:
                    sys.exit("the launch ended before the profile was taken")
                time.sleep(0.005)
            marks.append((steps_recorded(record), processes(run)))
        launcher.wait()
        team = json.load(open(report))
    (s0, before), (s1, after) = marks
    steps = s1 - s0
    totals = {"world-sim": [0.0, 0, 0], "robot": [0.0, 0, 0], "launcher": [0.0, 0, 0]}
    for pid, (kind, cpu, vol, invol) in after.items():
        if pid not in before:
            continue
        _, cpu0, vol0, invol0 = before[pid]
        t = totals[kind]
        t[0] += cpu - cpu0
        t[1] += vol - vol0
        t[2] += invol - invol0
    cores = os.cpu_count()
    cost = switch_cost_us()
    switches = sum(t[1] + t[2] for t in totals.values()) / steps
    print(f"N = {args.robots}, steps {s0}..{s1} of {args.steps}, {cores} cores")
    for kind, (cpu, vol, invol) in totals.items():
        print(f"  {kind:<9} CPU {cpu / steps * 1e3:8.2f} ms/step, switches "
              f"{vol / steps:8.0f} voluntary + {invol / steps:6.0f} involuntary per step")
    print(f"  team step p50 {team['team_step_latency_us']['p50'] / 1e3:.2f} ms, "
          f"p99 {team['team_step_latency_us']['p99'] / 1e3:.2f} ms; decision p50 "
          f"{team['decision_latency_us']['p50']:.0f} us, compute p50 {team['compute_us']['p50']:.0f} us")
    print(f"  one context switch here: {cost:.1f} us (pipe ping-pong); "
          f"{switches:.0f} switches per step -> floor {switches * cost / cores / 1e3:.2f} ms "
          f"per step on {cores} cores")
    cpu_total = sum(t[0] for t in totals.values()) / steps
    print(f"  all CPU per step {cpu_total * 1e3:.2f} ms -> floor {cpu_total / cores * 1e3:.2f} ms "
          f"per step on {cores} cores")


if __name__ == "__main__":
    main()
