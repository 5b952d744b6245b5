#!/usr/bin/env bash
# The queue's own throughput: for each worker count, vigild on a
# fresh scratch database (SQLite on local disk), a sweep of REPEATS x 360
# trials (Cumberland, N = 6 and 12, k = 0..N, 3 sources, 3 algorithms, PM
# true and false), and queue_bench's simulated workers, which run nothing:
# the trials per second that claims and reports through vigild can carry.
# Usage: [WORKERS="1 4 16 32"] [BATCH=100] [REPEATS=200] [VIGILD=path] bash bench/queue_bench.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
maps="${VIGIL_MAP_PATH:-../shared/maps/patrolling_sim}"
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
for workers in ${WORKERS:-1 4 16 32}; do
  rm -f "$tmp"/v.db*
  "${VIGILD:-$build/server/vigild}" --db "$tmp/v.db" --listen 127.0.0.1:0 --http-listen '' --maps "$maps" \
    --log-level warn > "$tmp/log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do grep -q "^listening on" "$tmp/log" && break; sleep 0.1; done
  # The gRPC address vigild prints on stdout (its log names other addresses too).
  addr=$(sed -n 's/^listening on //p' "$tmp/log" | head -1)
  cat > "$tmp/spec.json" <<JSON
{"name": "queue", "base_seed": 1, "repeats": ${REPEATS:-200},
 "maps": [{"map": "cumberland", "n": [6, 12], "sources": ["open", "corner", "obstructed"]}],
 "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [true, false]}}
JSON
  "$build/client/vigil" submit "$tmp/spec.json" --server "$addr" > /dev/null
  cpu0=$(awk '{print $14 + $15}' /proc/$pid/stat)
  "$build/bench/queue_bench" --server "$addr" --workers "$workers" --batch "${BATCH:-100}"
  cpu1=$(awk '{print $14 + $15}' /proc/$pid/stat)
  echo "  vigild CPU during the run: $(( (cpu1 - cpu0) * 1000 / $(getconf CLK_TCK) )) ms"
  kill $pid; wait $pid 2>/dev/null || true
done
