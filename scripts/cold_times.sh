#!/usr/bin/env bash
# What a newcomer waits for, measured on a fresh clone with a target folder of its own:
#   1. cold `cargo run --release -p launch` (its build, then the shipped default's run);
#   2. then `cargo build --release --workspace`, and which dependencies it compiled again;
#   3. cold `cargo test --workspace`: its build, then the tests themselves;
#   4. after a one-line change in `tracking`, the test build again.
# Usage: scripts/cold_times.sh [REF] (default HEAD). Needs the registry's crates downloaded
# (`cargo fetch`) and a quiet machine: anything else running is in the figures. Each step's
# `cargo --timings` report is kept in the clone, whose path is printed.
set -euo pipefail
REF=${1:-HEAD}
REPO=$(cd "$(dirname "$0")/.." && pwd)
WORK=$(mktemp -d /tmp/cold-times.XXXXXX)
git clone --quiet --no-hardlinks "$REPO" "$WORK/src"
cd "$WORK/src"
git checkout --quiet "$REF"
export CARGO_TARGET_DIR="$WORK/target"
unset RUSTFLAGS CARGO_INCREMENTAL
echo "clone of $(git rev-parse --short HEAD) in $WORK; $(nproc) cores; load $(cut -d' ' -f1-3 /proc/loadavg)"

# Seconds taken by a command, its output kept in $WORK/<name>.log.
timed() {
  local name=$1
  shift
  local start end
  start=$(date +%s.%N)
  "$@" > "$WORK/$name.log" 2>&1 || { echo "$name failed: $WORK/$name.log" >&2; return 1; }
  end=$(date +%s.%N)
  echo "$end - $start" | bc
}

# The dependencies (name version) a build's log says it compiled: not the workspace's own
# crates, but the vendored ones.
compiled() {
  grep -E '^\s+Compiling ' "$WORK/$1.log" | grep -v "($WORK/src/[^v]" |
    awk '{print $2, $3}' | sort -u
}

minutes() { printf '%d min %02d s' "$(echo "$1 / 60" | bc)" "$(echo "$1 % 60 / 1" | bc)"; }

launch_build=$(timed release-launch cargo build --release -p launch --timings)
launch_run=$(timed release-launch-run cargo run --release -p launch)
echo "cold cargo run --release -p launch: $(minutes "$(echo "$launch_build + $launch_run" | bc)") (build $(minutes "$launch_build"), run $(minutes "$launch_run"))"

workspace=$(timed release-workspace cargo build --release --workspace --timings)
again=$(comm -12 <(compiled release-launch) <(compiled release-workspace) | wc -l)
new=$(compiled release-workspace | wc -l)
echo "then cargo build --release --workspace: $(minutes "$workspace") ($new dependencies compiled, $again of them compiled a second time)"
comm -12 <(compiled release-launch) <(compiled release-workspace) | sed 's/^/  again: /'

test_build=$(timed test-build cargo test --workspace --no-run --timings)
test_run=$(timed test-run cargo test --workspace)
tests=$(grep -Eo '^test result: ok\. [0-9]+ passed' "$WORK/test-run.log" | awk '{s += $4} END {print s}')
binaries=$(grep -cE '^\s+Running ' "$WORK/test-run.log")
echo "cold cargo test --workspace: $(minutes "$(echo "$test_build + $test_run" | bc)") (build $(minutes "$test_build"), tests $(minutes "$test_run"): $tests passed in $binaries test binaries)"

# A one-line change in the domain crate every other crate depends on.
echo 'pub const COLD_TIMES_PROBE: u32 = 1;' >> tracking/src/lib.rs
changed=$(timed test-build-changed cargo test --workspace --no-run)
echo "after a one-line change in tracking, the test build: $(minutes "$changed")"
git checkout --quiet tracking/src/lib.rs
echo "logs and cargo --timings reports: $WORK (remove it when done)"
