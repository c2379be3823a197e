#!/usr/bin/env python3
"""What the ROS 2 path costs a decision, against zenoh's own round trip on this host.

    scripts/ros2_latency.py [--bin target/release] [--robots 8] [--steps 200]
                            [--period-ms 100] [--out docs/ros2-latency.json]

In one sitting: records an episode of --robots robots with world-sim (iceoryx2) and its
sensor logs, runs the same team over zenoh between 2 simulated hosts, then drives it over
ROS 2 (`launch --ros2`, every robot driven by `examples/ros2_driver.py` through one
`launch router`), and last measures zenoh's own round trip between two Python sessions
through that router (a put answered by a put, 500 times, 10 ms apart).

For the ROS 2 runs (the team, and one robot alone: its decision not queued behind seven
others on two cores), per robot and step: from the driver's publishing of the step's pose and
detections to its receiving the goal, less the robot's own decision time (its diagnostics'
`decision_us`): what the ROS 2 hop there and back adds. Prints the three decision p50s (the
robots' own figure, reading received -> action sent), the ROS 2 addition's p50/p90 and the
zenoh round trip's, and their ratio; writes them to --out as JSON. Uses the readers'
virtual environment `target/tmp/python-readers` that `cargo test` makes.
"""
import argparse, json, os, statistics, subprocess, sys, tempfile, threading, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PYTHON = os.path.join(ROOT, "target", "tmp", "python-readers", "bin", "python")
DRIVER = os.path.join(ROOT, "examples", "ros2_driver.py")


def quantile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))]


def launch(bin_dir, *args):
    cmd = [os.path.join(bin_dir, "launch"), *map(str, args)]
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {done.stderr}")


def report(path):
    with open(path) as f:
        return json.load(f)


def zenoh_round_trip(endpoint, count=500):
    import zenoh
    def session():
        config = zenoh.Config()
        config.insert_json5("mode", '"peer"')
        config.insert_json5("connect/endpoints", json.dumps([endpoint]))
        config.insert_json5("scouting/multicast/enabled", "false")
        return zenoh.open(config)
    a, b = session(), session()
    echo = b.declare_publisher("bench/pong")
    b.declare_subscriber("bench/ping", lambda s: echo.put(s.payload.to_bytes()))
    got = threading.Event()
    a.declare_subscriber("bench/pong", lambda s: got.set())
    ping = a.declare_publisher("bench/ping")
    time.sleep(1.0)
    rtts = []
    for _ in range(count):
        got.clear()
        start = time.perf_counter_ns()
        ping.put(b"x" * 64)
        if got.wait(1.0):
            rtts.append((time.perf_counter_ns() - start) / 1000)
        time.sleep(0.01)
    a.close(); b.close()
    return rtts


def drive_over_ros2(a, tmp, logs, robots, endpoint, what):
    """`launch --ros2` with a driver per robot; the ROS 2 path's addition per robot-step."""
    epoch = int(time.time() * 1000) + 8000 + 500 * robots
    team = subprocess.Popen([os.path.join(a.bin, "launch"), "--robots", str(robots),
                             "--steps", str(a.steps), "--period-ms", str(a.period_ms),
                             "--ros2", "--ros-router", endpoint, "--clock-epoch-ms", str(epoch),
                             "--memory-sample-ms", "0", "--report", f"{tmp}/{what}.json",
                             "--record", f"{tmp}/{what}.jsonl"],
                            stdout=subprocess.DEVNULL)
    drivers = [subprocess.Popen([PYTHON, DRIVER, "--log", f"{logs}/robot-{i}.jsonl",
                                 "--robot", str(i), "--connect", endpoint, "--epoch-ms",
                                 str(epoch), "--period-ms", str(a.period_ms), "--out",
                                 f"{tmp}/{what}-heard-{i}.jsonl"]) for i in range(robots)]
    for d in drivers:
        d.wait()
    if team.wait() != 0:
        sys.exit(f"the ROS 2 team ({what}) failed")
    added = []
    for i in range(robots):
        lines = [json.loads(l) for l in open(f"{tmp}/{what}-heard-{i}.jsonl")]
        sent = {l["step"]: l["received_ns"] for l in lines if l["topic"] == "published"}
        goals = [l for l in lines if l["topic"] == "goal"]
        decided = [l for l in lines if l["topic"] == "diagnostics"]
        for goal, diag in zip(goals, decided):
            step = int(diag["values"]["step"])
            if step in sent:
                total_us = (goal["received_ns"] - sent[step]) / 1000
                added.append(total_us - float(diag["values"]["decision_us"]))
    return added


def summary(values):
    return {"p50": quantile(values, 0.5), "p90": quantile(values, 0.9), "samples": len(values)}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--bin", default=os.path.join(ROOT, "target", "release"))
    p.add_argument("--robots", type=int, default=8)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--period-ms", type=int, default=100)
    p.add_argument("--out", default=os.path.join(ROOT, "docs", "ros2-latency.json"))
    a = p.parse_args()
    tmp = tempfile.mkdtemp(prefix="ros2-latency-")
    common = ["--steps", a.steps, "--seed", 5, "--period-ms", a.period_ms,
              "--memory-sample-ms", 0]
    team, alone = os.path.join(tmp, "logs"), os.path.join(tmp, "alone")
    launch(a.bin, "--robots", a.robots, *common, "--record-sensors", team,
           "--report", f"{tmp}/ipc.json", "--record", f"{tmp}/ipc.jsonl")
    launch(a.bin, "--robots", a.robots, *common, "--hosts", 2, "--report", f"{tmp}/zenoh.json")
    launch(a.bin, "--robots", 1, *common, "--record-sensors", alone,
           "--report", f"{tmp}/alone.json")
    router = subprocess.Popen([os.path.join(a.bin, "launch"), "router", "--zenoh-listen",
                               "tcp/127.0.0.1:0"], stdout=subprocess.PIPE, text=True)
    endpoint = router.stdout.readline().strip().rsplit(" ", 1)[1]
    added_team = drive_over_ros2(a, tmp, team, a.robots, endpoint, "ros2")
    added_alone = drive_over_ros2(a, tmp, alone, 1, endpoint, "ros2-alone")
    rtts = zenoh_round_trip(endpoint)
    router.terminate()
    decision = {way: report(f"{tmp}/{way}.json") for way in ("ipc", "zenoh", "ros2")}

    def p50(r):
        q = r.get("decision_latency_us")
        return q["p50"] if q else None
    served = [json.loads(l)["actions"] for l in open(f"{tmp}/ipc.jsonl")]
    driven = [json.loads(l)["actions"] for l in open(f"{tmp}/ros2.jsonl")]
    out = {
        "robots": a.robots, "steps": a.steps, "period_ms": a.period_ms,
        "decision_p50_us": {way: p50(r) for way, r in decision.items()},
        "ros2_missed_actions": decision["ros2"]["missed_actions"],
        "ros2_steps_with_the_recorded_actions": sum(s == d for s, d in zip(served, driven)),
        "ros2_added_us_team": summary(added_team),
        "ros2_added_us_one_robot": summary(added_alone),
        "zenoh_round_trip_us": summary(rtts),
    }
    out["ratio_p50_one_robot"] = (out["ros2_added_us_one_robot"]["p50"]
                                  / out["zenoh_round_trip_us"]["p50"])
    out["ratio_p50_team"] = out["ros2_added_us_team"]["p50"] / out["zenoh_round_trip_us"]["p50"]
    with open(a.out, "w") as f:
        json.dump(out, f, indent=2)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
