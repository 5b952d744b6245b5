#!/usr/bin/env bash
# The load check: 64 clients (half gRPC, half REST) poll a sweep's
# status and results while 4 workers run it; no call may fail and neither
# vigild nor a worker may log "database is locked".
#
# Starts vigild on a scratch database, submits a sweep big enough to keep the
# workers busy throughout (Cumberland, N = 6 and 12, k = 0..N, 3 sources,
# 3 algorithms, PM true and false, REPEATS repeats: 360 trials a repeat),
# starts WORKERS `vigil-worker --threads 1`, waits for the first results,
# runs load_bench for DURATION seconds, stops everything, searches the logs
# for SQLite contention and errors, and prints a summary. Exit status 0 only
# when no call failed and the logs are clean.
#
# Usage: bash bench/load_bench.sh [BUILD_DIR] [-- extra load_bench flags]
# Environment: DURATION (30), CLIENTS (64), WORKERS (4), REPEATS (100),
#   THINK_MS (0), KEEP_LOGS=DIR (copy the logs there), VIGILD=PATH (run that
#   vigild binary instead of BUILD_DIR's), VIGIL_TOKEN /
#   VIGIL_TOKEN_FILE (then vigild requires the token and every client sends it).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build
if [[ $# -gt 0 && $1 != -- ]]; then build=$1; shift; fi
[[ ${1:-} == -- ]] && shift
duration=${DURATION:-30}
clients=${CLIENTS:-64}
workers=${WORKERS:-4}
repeats=${REPEATS:-100}
think=${THINK_MS:-0}
maps=../shared/maps/patrolling_sim
for b in server/vigild worker/vigil-worker client/vigil bench/load_bench; do
  [[ -x $build/$b ]] || { echo "load_bench.sh: $build/$b is not built" >&2; exit 2; }
done

tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [[ -n ${KEEP_LOGS:-} ]]; then mkdir -p "$KEEP_LOGS" && cp "$tmp"/*.log "$tmp"/*.out "$KEEP_LOGS"/ 2>/dev/null || true; fi
  rm -rf "$tmp"
}
trap cleanup EXIT
# Private copies: a rebuild in the build folder cannot swap a binary mid-run.
mkdir -p "$tmp/bin"
for b in server/vigild worker/vigil-worker client/vigil bench/load_bench; do cp "$build/$b" "$tmp/bin/"; done
[[ -n ${VIGILD:-} ]] && cp "$VIGILD" "$tmp/bin/vigild"  # another vigild to compare
bin=$tmp/bin

"$bin/vigild" --db "$tmp/v.db" --listen 127.0.0.1:0 --http-listen 127.0.0.1:0 --maps "$maps" \
  > "$tmp/vigild.out" 2> "$tmp/vigild.log" &
vigild=$!
pids+=("$vigild")
for _ in $(seq 100); do grep -q "^listening on" "$tmp/vigild.out" && break; sleep 0.1; done
grep -q "^listening on" "$tmp/vigild.out" || { echo "load_bench.sh: vigild did not start" >&2; cat "$tmp/vigild.log" >&2; exit 2; }
addr=$(sed -n 's/^listening on //p' "$tmp/vigild.out")
http=$(sed -n 's/^rest api on //p' "$tmp/vigild.out")

cat > "$tmp/spec.json" <<JSON
{"name": "load", "base_seed": 1, "repeats": $repeats,
 "maps": [{"map": "cumberland", "n": [6, 12], "sources": ["open", "corner", "obstructed"]}],
 "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [true, false]}}
JSON
sweep=$("$bin/vigil" submit "$tmp/spec.json" --server "$addr" 2> "$tmp/submit.log" | tail -1)
echo "vigild gRPC $addr, REST $http; sweep $sweep: $(cat "$tmp/submit.log")"

for i in $(seq "$workers"); do
  "$bin/vigil-worker" --server "$addr" --threads 1 --map-path "$maps" --name "load-$i" \
    > "$tmp/worker-$i.out" 2> "$tmp/worker-$i.log" &
  pids+=("$!")
done
# The workers are busy before the measurement starts.
for _ in $(seq 200); do
  done_now=$("$bin/vigil" status "$sweep" --server "$addr" --format json 2>/dev/null |
    sed -n 's/.*"done": *\([0-9]*\).*/\1/p' | head -1)
  [[ ${done_now:-0} -gt 0 ]] && break
  sleep 0.1
done
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"

# What shares the machine, sampled half-way through the measurement.
(sleep "$(awk -v d="$duration" 'BEGIN { print d / 2 }')"; top -b -n 2 -d 2 -w 200 | awk '/^top -/ { n++ } n == 2') \
  > "$tmp/top.txt" 2>/dev/null &
sampler=$!
set +e
"$bin/load_bench" --server "$addr" --http "$http" --sweep "$sweep" --clients "$clients" \
  --duration "$duration" --think-ms "$think" "$@" | tee "$tmp/load_bench.out"
bench_rc=${PIPESTATUS[0]}
set -e
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
wait "$sampler" 2>/dev/null || true
if [[ -s $tmp/top.txt ]]; then
  echo "half-way, over 2 s: $(grep '^%Cpu' "$tmp/top.txt" | head -1)"
  echo "  busiest (%CPU of one core, command): $(awk '/^ *PID/ { p = 1; next } p && $9 > 0.5 && k++ < 10 {
    printf "%s%s %s", (k > 1 ? ", " : ""), $9, $12 }' "$tmp/top.txt")"
fi

# Every process still alive before we stop it: none crashed under load.
dead=0
for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null || { echo "process $p had exited before the end" >&2; dead=1; }; done
for p in "${pids[@]:1}"; do kill -TERM "$p" 2>/dev/null || true; done
for p in "${pids[@]:1}"; do wait "$p" 2>/dev/null || true; done
kill -TERM "$vigild" 2>/dev/null || true
wait "$vigild" 2>/dev/null || true
pids=()

logs=("$tmp/vigild.out" "$tmp/vigild.log" "$tmp"/worker-*.out "$tmp"/worker-*.log)  # spdlog writes to stdout
locked=$(cat "${logs[@]}" | grep -ciE "database is locked|SQLITE_BUSY" || true)
errors=$(cat "${logs[@]}" | grep -ciE "\[(error|critical)\]" || true)
warnings=$(cat "${logs[@]}" | grep -ciE "\[warn(ing)?\]" || true)
echo "logs: $locked 'database is locked'/SQLITE_BUSY, $errors errors, $warnings warnings (vigild and $workers workers)"
if [[ $locked -gt 0 || $errors -gt 0 || $warnings -gt 0 ]]; then
  grep -HiE "database is locked|SQLITE_BUSY|\[(error|critical|warn|warning)\]" "${logs[@]}" | sed "s|$tmp/||" | head -20
fi
status=ok
[[ $bench_rc -ne 0 || $locked -gt 0 || $errors -gt 0 || $dead -ne 0 ]] && status=FAILED
echo "summary: load_bench exit $bench_rc, database-locked lines $locked, error lines $errors, crashed processes $dead: $status"
[[ $status == ok ]]
