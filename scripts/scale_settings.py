#!/usr/bin/env python3
"""Team step and late messages at two team sizes under several launcher settings.

Runs `launch` (gnn, the shipped bundle, seed 1, through `scaling.py`'s `launch`) at each size
under each setting, the settings and sizes interleaved within every repeat so that a drift of
the machine falls on all of them alike, and prints the medians. Used for docs/results.md,
"Late messages are queued robots".

    cargo build --release --workspace
    python3 scripts/scale_settings.py --sizes 64,256 --repeats 3 --out /tmp/scale-settings.json
"""
import argparse
import json
import os
import statistics
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scaling import launch  # noqa: E402

SETTINGS = {
    "hop deadline 50 ms": ["--hop-deadline-us", "50000"],
    "hop deadline 150 ms": ["--hop-deadline-us", "150000"],
    "--link-all, 50 ms": ["--link-all", "--hop-deadline-us", "50000"],
    "launcher's default": [],
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", default="target/release")
    parser.add_argument("--sizes", default="64,256")
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", help="write every run as JSON")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.repeats):
            for name, extra in SETTINGS.items():
                for n in sizes:
                    r = launch(args.bin, tmp, n, args.steps, extra)
                    runs.setdefault(name, {}).setdefault(n, []).append(r)
                    print(f"repeat {rep}: {name}, N = {n}: team p50 {r['team_p50']:.0f} us, "
                          f"{r['missed_neighbour_messages']} late", file=sys.stderr)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(runs, f, indent=1)
    for name, by_size in runs.items():
        for n, rs in by_size.items():
            med = lambda key: statistics.median(r[key] for r in rs)  # noqa: E731
            print(f"{name:22} N = {n:4}: start-up {med('startup_ms'):7.0f} ms, team step p50 "
                  f"{med('team_p50') / 1000:6.1f} ms, p99 {med('team_p99') / 1000:6.1f} ms, "
                  f"late {[r['missed_neighbour_messages'] for r in rs]}, "
                  f"first contacts {[r['first_contact_misses'] for r in rs]}")


if __name__ == "__main__":
    main()
