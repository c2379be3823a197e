#!/usr/bin/env bash
# Decision latency of a team over plain TCP against the same team over mutual TLS, between
# two machines played by two Linux network namespaces (veth pair, private /dev/shm and
# /tmp), with docs/deployment.md's commands: robot j on machine j % 2, the router and
# world-sim on machine A. Runs alternate TCP/TLS so both see the same machine load.
# Needs root. Usage: scripts/tls_latency.sh [BIN_DIR] [ROBOTS] [STEPS] [REPEATS]
# (defaults: target/release 10 200 5), the binaries built with TLS
# (`cargo build --release --workspace --features tls`). Prints a markdown table: per transport, the medians
# over the runs of each run's decision p50 and p90 (every robot-step of the record), and
# TLS's p90 as a ratio to TCP's; every run must complete with no missing action.
set -euo pipefail
BIN=$(cd "${1:-target/release}" && pwd)
ROBOTS=${2:-10}
STEPS=${3:-200}
REPEATS=${4:-5}
# Not under /tmp: each machine mounts its own /tmp, and the certificates and records must
# be seen from every machine and from here.
WORK=$(mktemp -d /var/tmp/tls-latency.XXXXXX)
HOLDERS=()
cleanup() {
  for pid in "${HOLDERS[@]}"; do kill "$pid" 2>/dev/null || true; done
  rm -rf "$WORK"
}
trap cleanup EXIT

# A machine: a process holding new network and mount namespaces, tmpfs on /dev/shm and /tmp;
# its pid is the last of HOLDERS.
machine() {
  unshare --net --mount --propagation private -- sleep infinity > /dev/null 2>&1 &
  local pid=$!
  HOLDERS+=("$pid")
  while [ "$(readlink /proc/$pid/ns/net)" = "$(readlink /proc/$$/ns/net)" ]; do sleep 0.01; done
  nsenter -t "$pid" --mount -- sh -c 'mount -t tmpfs tmpfs /dev/shm && mount -t tmpfs tmpfs /tmp'
}
machine
A=${HOLDERS[-1]}
machine
B=${HOLDERS[-1]}
ip link add eth0 netns "$A" type veth peer name eth0 netns "$B"
nsenter -t "$A" --net sh -c 'ip addr add 10.77.0.1/24 dev eth0 && ip link set eth0 up && ip link set lo up'
nsenter -t "$B" --net sh -c 'ip addr add 10.77.0.2/24 dev eth0 && ip link set eth0 up && ip link set lo up'
# Runs a command on a machine, in the background only: the subshell becomes the command
# (exec), so that `$!` is its pid and a signal sent to it reaches it.
on() { local pid=$1; shift; exec nsenter -t "$pid" --net --mount -- "$@"; }

"$BIN/launch" certs --out "$WORK/certs" --machine a=10.77.0.1 --machine b=10.77.0.2 > /dev/null
FLAGS=$("$BIN/launch" robot-flags --robots "$ROBOTS")

# One run over `$1` (tcp or tls); prints "p50 p90" of the record's decision latencies.
run() {
  local scheme=$1 record="$WORK/$1-$2.jsonl"
  local config_a=() config_b=()
  if [ "$scheme" = tls ]; then
    config_a=(--zenoh-config "$WORK/certs/a/zenoh.json5")
    config_b=(--zenoh-config "$WORK/certs/b/zenoh.json5")
  fi
  local router=$scheme/10.77.0.1:7447
  on "$A" "$BIN/launch" router "${config_a[@]}" --zenoh-listen "$scheme/0.0.0.0:7447" > /dev/null &
  local router_pid=$!
  on "$A" "$BIN/world-sim" serve --run field --robots "$ROBOTS" --steps "$STEPS" --period-ms 50 \
    --hosts 2 "${config_a[@]}" --zenoh-connect "$router" --zenoh-listen "$scheme/0.0.0.0:7448" \
    --record "$record" > /dev/null &
  local sim=$! robots=()
  for ((id = 0; id < ROBOTS; id++)); do
    local host=$A config=("${config_a[@]}")
    if ((id % 2)); then host=$B config=("${config_b[@]}"); fi
    # shellcheck disable=SC2086
    on "$host" "$BIN/robot-node" --run field --id "$id" --team "$ROBOTS" --policy gnn $FLAGS \
      --hosts 2 "${config[@]}" --zenoh-connect "$router" \
      --zenoh-listen "$scheme/0.0.0.0:$((7449 + id))" > /dev/null &
    robots+=($!)
  done
  wait "$sim"
  for robot in "${robots[@]}"; do wait "$robot"; done
  kill -INT "$router_pid"
  wait "$router_pid" || true
  python3 - "$record" "$STEPS" <<'PY'
import json, statistics, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
missing = sum(len(l["missing"]) for l in lines)
assert len(lines) == int(sys.argv[2]) and missing == 0, f"{len(lines)} steps, {missing} missing"
d = sorted(r["decision_us"] for l in lines for r in l["robots"])
q = statistics.quantiles(d, n=10)
print(f"{q[4]:.0f} {q[8]:.0f}")
PY
}

declare -A P50 P90
for ((r = 0; r < REPEATS; r++)); do
  for scheme in tcp tls; do
    read -r p50 p90 < <(run "$scheme" "$r")
    P50[$scheme]+="$p50 "
    P90[$scheme]+="$p90 "
    echo "run $r $scheme: decision p50 $p50 us, p90 $p90 us" >&2
  done
done
median() { tr ' ' '\n' | grep . | sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
echo "| transport | decision p50 (us) | decision p90 (us) |"
echo "|---|---|---|"
for scheme in tcp tls; do
  echo "| $scheme | $(echo "${P50[$scheme]}" | median) | $(echo "${P90[$scheme]}" | median) |"
done
tcp90=$(echo "${P90[tcp]}" | median)
tls90=$(echo "${P90[tls]}" | median)
echo "TLS p90 / TCP p90: $(echo "scale=2; $tls90 / $tcp90" | bc) ($ROBOTS robots, $STEPS steps, $REPEATS runs each, medians)"
