#!/usr/bin/env python3
"""Whether the wire's capacities hold a scenario's detections: expected and observed counts.

    scripts/capacity.py --sensing-range 20 RECORD.jsonl [RECORD.jsonl ...]   (needs numpy)

A robot's detections carry at most MAX_SENSED_ROBOTS robots (those within the sensing
range r_s) and MAX_SENSED_TARGETS targets (those within the union of its five sweeps: a
plus of arms d_m + h long and 2h + 1 wide). For each record (world-sim's JSON lines, which
hold the world of every step), prints the expected counts for a uniform placement
(robot density N / area times the disc pi r_s^2; target density times the plus's cells) and
the largest counts any robot had at any step, against the capacities.
"""
import argparse, json, math

MAX_SENSED_ROBOTS = 128  # wire/src/payload.rs
MAX_SENSED_TARGETS = 512


def counts(world, sensing_range):
    """The largest numbers of sensed robots and of targets in reach over the step's robots."""
    import numpy as np

    d, h = world["move_length"], world["half_width"]
    arm = d + h
    robots = np.array(world["robots"], dtype=np.int64).reshape(-1, 2)
    targets = np.array(world["targets"], dtype=np.int64).reshape(-1, 2)
    gap = robots[:, None, :] - robots[None, :, :]
    near = (gap ** 2).sum(axis=2) <= sensing_range ** 2
    most_robots = int((near.sum(axis=1) - 1).max())  # a robot is not its own neighbour
    dx = np.abs(targets[None, :, 0] - robots[:, None, 0])
    dy = np.abs(targets[None, :, 1] - robots[:, None, 1])
    reach = ((dy <= h) & (dx <= arm)) | ((dx <= h) & (dy <= arm))
    return most_robots, int(reach.sum(axis=1).max())


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sensing-range", type=float, required=True)
    parser.add_argument("records", nargs="+")
    args = parser.parse_args()
    print("| record | N | steps | expected robots in r_s | most robots in r_s (capacity "
          f"{MAX_SENSED_ROBOTS}) | expected targets in reach | most targets in reach "
          f"(capacity {MAX_SENSED_TARGETS}) |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for path in args.records:
        most_r = most_t = steps = 0
        expected_r = expected_t = 0.0
        n = 0
        for line in open(path):
            step = json.loads(line)
            world = step.get("world")
            if world is None:
                continue
            steps += 1
            n = len(world["robots"])
            area = world["width"] * world["height"]
            d, h = world["move_length"], world["half_width"]
            plus = 2 * (2 * h + 1) * (2 * (d + h) + 1) - (2 * h + 1) ** 2
            expected_r = (n - 1) / area * math.pi * args.sensing_range ** 2
            expected_t = len(world["targets"]) / area * plus
            r, t = counts(world, args.sensing_range)
            most_r, most_t = max(most_r, r), max(most_t, t)
        print(f"| {path} | {n} | {steps} | {expected_r:.1f} | {most_r} | {expected_t:.1f} "
              f"| {most_t} |")


if __name__ == "__main__":
    main()
