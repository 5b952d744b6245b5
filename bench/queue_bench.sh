#!/usr/bin/env bash
# Starts vigild on a scratch database, submits a sweep of 14,400 trials
# (Cumberland, N = 6 and 12, k = 0..N, 3 sources, 3 algorithms, PM true and
# false, 40 repeats) and runs queue_bench, a worker that runs nothing,
# against it: the trials per second the queue itself can carry.
# Usage: bash bench/queue_bench.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
"$build/server/vigild" --db "$tmp/v.db" --listen 127.0.0.1:0 --http-listen '' --maps ../shared/maps/patrolling_sim \
  > "$tmp/log" 2>&1 &
for _ in $(seq 100); do grep -q "^listening on" "$tmp/log" && break; sleep 0.1; done
# The gRPC address vigild prints on stdout (its log names other addresses too).
addr=$(sed -n 's/^listening on //p' "$tmp/log" | head -1)
cat > "$tmp/spec.json" <<'JSON'
{"name": "queue", "base_seed": 1, "repeats": 40,
 "maps": [{"map": "cumberland", "n": [6, 12], "sources": ["open", "corner", "obstructed"]}],
 "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [true, false]}}
JSON
"$build/client/vigil" submit "$tmp/spec.json" --server "$addr" > /dev/null
"$build/bench/queue_bench" --server "$addr" --batch "${BATCH:-100}"
