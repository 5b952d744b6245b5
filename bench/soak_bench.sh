#!/usr/bin/env bash
# vigild's memory under sustained use: ROUNDS rounds, each a new sweep run
# to the end by WORKERS one-thread workers while a watch follows it, then
# its results (both units), two trial-table pages (sorted, filtered), its
# configurations, the replay of one done trial, and the results of every
# sweep so far. vigild's RSS (VmRSS) is printed after each round, with
# what its caches say they hold, so the curve can be seen: it must level
# off at what the caches are configured to hold (docs/PERFORMANCE.md).
#
#   [ROUNDS=N] [REPEATS=R] [PRESET=paper|demo] [WORKERS=W] [VIGILD=path] \
#     [VIGILD_ARGS='--table-cache-bytes ...'] bash bench/soak_bench.sh [BUILD_DIR]
#
# The default is the paper preset at one repeat (5,832 trials a sweep),
# 8 rounds: about 2 minutes on 2 cores. REPEATS=15 is the paper itself.
# TRIM_PROBE=1 then has gdb call malloc_trim(0) inside vigild and prints
# its RSS again: what is left is live, the difference was free memory the
# allocator kept.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
maps=../shared/maps/patrolling_sim
rounds=${ROUNDS:-8}
preset=${PRESET:-paper}
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT

"$build/client/vigil" sweep preset "$preset" | jq --argjson r "${REPEATS:-1}" '.repeats = $r' > "$tmp/spec.json"
# shellcheck disable=SC2086
"${VIGILD:-$build/server/vigild}" --db "$tmp/v.db" --listen 127.0.0.1:0 --http-listen 127.0.0.1:0 \
  --maps "$maps" ${VIGILD_ARGS:-} > "$tmp/vigild.log" 2>&1 &
vigild_pid=$!
for _ in $(seq 100); do grep -q "^listening on" "$tmp/vigild.log" && break; sleep 0.1; done
addr=$(sed -n 's/^listening on //p' "$tmp/vigild.log" | head -1)
rest="http://$(sed -n 's/^rest api on //p' "$tmp/vigild.log" | head -1)"
for w in $(seq "${WORKERS:-2}"); do
  "$build/worker/vigil-worker" --server "$addr" --threads 1 --name "w$w" --map-path "$maps" > "$tmp/w$w.log" 2>&1 &
done

rss() { awk '/^VmRSS/ {printf "%.1f", $2 / 1024}' "/proc/$vigild_pid/status"; }
gauge() { curl -s "$rest/metrics" | awk -v g="$1" '$1 == g {printf "%.1f", $2 / 1048576}'; }
get() { curl -sf -o /dev/null --max-time 300 "$rest$1"; }

echo "round sweeps trials rss_mb table_cache_mb report_cache_mb replay_worlds"
echo "0 0 0 $(rss) $(gauge vigil_table_cache_bytes) $(gauge vigil_report_cache_bytes) -"
ids=()
for round in $(seq "$rounds"); do
  id=$(curl -sf -X POST -H 'Content-Type: application/json' --data-binary @"$tmp/spec.json" \
    "$rest/api/v1/sweeps" | jq -r .sweep.id)
  ids+=("$id")
  # The watch: progress events until the sweep ends.
  curl -sfN --max-time 900 "$rest/api/v1/sweeps/$id/events" > /dev/null || true
  until [[ $(curl -sf "$rest/api/v1/sweeps/$id" | jq -r .sweep.state) == done ]]; do sleep 0.2; done
  get "/api/v1/sweeps/$id/results"
  get "/api/v1/sweeps/$id/results?unit=configuration"
  get "/api/v1/sweeps/$id/trials?page_size=50&order_by=ttf%20desc"
  get "/api/v1/sweeps/$id/trials?page_size=50&filter=found%3Dtrue&offset=100"
  get "/api/v1/sweeps/$id/configurations"
  get "/api/v1/sweeps/$id/trials/$((round * 7))/replay"
  for other in "${ids[@]}"; do get "/api/v1/sweeps/$other/results"; done
  trials=$(curl -sf "$rest/api/v1/sweeps/$id" | jq -r .sweep.total)
  worlds=$(curl -s "$rest/metrics" | awk '$1 == "vigil_replay_worlds" {print $2}')
  echo "$round ${#ids[@]} $trials $(rss) $(gauge vigil_table_cache_bytes) $(gauge vigil_report_cache_bytes) $worlds"
done
if [[ -n ${TRIM_PROBE:-} ]]; then
  gdb -p "$vigild_pid" -batch -ex 'call (int) malloc_trim(0)' > /dev/null 2>&1 || true
  echo "after malloc_trim(0): $(rss) MB"
fi
