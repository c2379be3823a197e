#!/usr/bin/env bash
# Runs the two-machine team of docs/deployment.md on this machine, command for command, with
# both "machines" on loopback (A=B=127.0.0.1; every process listens on its own port, so they
# do not collide). Usage: scripts/deployment_on_loopback.sh [BIN_DIR] (default target/release).
# Prints the members of the run as the network sees them and world-sim's summary; exits
# non-zero if the episode did not complete with every robot answering.
set -euo pipefail
BIN=${1:-target/release}
export PATH="$(cd "$BIN" && pwd):$PATH"
WORK=$(mktemp -d)
cd "$WORK"
trap 'pkill -TERM -f "robot-node --run field" 2>/dev/null || true; kill $(jobs -p) 2>/dev/null || true; rm -rf "$WORK"' EXIT

A=127.0.0.1   # machine A: the router, world-sim, robots 0 and 2
B=127.0.0.1   # machine B: robots 1 and 3

# --- machine A ---
launch router --zenoh-listen tcp/0.0.0.0:7447 > router.out &
sleep 1
FLAGS=$(launch robot-flags --scenario paper --robots 4)
world-sim serve --run field --robots 4 --steps 200 --period-ms 100 --hosts 2 \
  --zenoh-connect tcp/$A:7447 --zenoh-listen tcp/0.0.0.0:7448 --record field.jsonl > summary.json &
SIM=$!
for id in 0 2; do
  robot-node --run field --id $id --team 4 --policy gnn $FLAGS --hosts 2 \
    --zenoh-connect tcp/$A:7447 --zenoh-listen tcp/0.0.0.0:$((7449 + id)) > /dev/null &
done

# --- machine B ---
for id in 1 3; do
  robot-node --run field --id $id --team 4 --policy gnn $FLAGS --hosts 2 \
    --zenoh-connect tcp/$A:7447 --zenoh-listen tcp/0.0.0.0:$((7449 + id)) > /dev/null &
done

# --- either machine: do they see each other? ---
sleep 3
launch members --run field --zenoh-connect tcp/$A:7447

wait $SIM
cat summary.json
python3 - <<'PY'
import json
lines = [json.loads(l) for l in open("field.jsonl")]
missing = sum(len(l["missing"]) for l in lines)
network = sum(l["messages"]["network"] for l in lines)
print(f"{len(lines)} steps recorded, {missing} missing actions, {network} observations and actions over zenoh")
assert len(lines) == 200 and missing == 0 and network > 0
PY
