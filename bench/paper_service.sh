#!/usr/bin/env bash
# The `paper` preset through the service against the same trials in one
# process (SPEC section 5's sweep budget): wall time of `vigil submit --preset paper
# --watch` with vigild and 2 one-thread workers, wall time of
# `vigil sweep run --preset paper --threads 2`, their ratio (the efficiency)
# and whether the two trial tables agree row for row.
#
#   [REPEATS=N] [VIGILD=path] [VIGIL_WORKER=path] bash bench/paper_service.sh [BUILD_DIR]
#
# VIGILD and VIGIL_WORKER name other binaries to measure (another build).
# All 87,480 trials, twice: about 6 minutes on 2 cores. Run it on an
# otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
maps=../shared/maps/patrolling_sim
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
now() { date +%s.%N; }
calc() { python3 -c "print(round($1, 3))"; }

# REPEATS: the preset with fewer repeats per configuration (15 in the paper),
# for a quicker comparison of builds.
if [[ -n ${REPEATS:-} ]]; then
  "$build/client/vigil" sweep preset paper | jq --argjson r "$REPEATS" '.repeats = $r' > "$tmp/spec.json"
  spec=("$tmp/spec.json")
else
  spec=(--preset paper)
fi
t0=$(now)
"$build/client/vigil" sweep run "${spec[@]}" --threads 2 --map-path "$maps" --out "$tmp/local.csv" --quiet
t1=$(now)
local_s=$(calc "$t1 - $t0")

"${VIGILD:-$build/server/vigild}" --db "$tmp/v.db" --listen 127.0.0.1:0 --http-listen '' --maps "$maps" \
  > "$tmp/vigild.log" 2>&1 &
vigild_pid=$!
for _ in $(seq 100); do grep -q "^listening on" "$tmp/vigild.log" && break; sleep 0.1; done
# The gRPC address vigild prints on stdout: the first address in its log was
# REST's (the default 127.0.0.1:8080), which the workers then dialled.
addr=$(sed -n 's/^listening on //p' "$tmp/vigild.log" | head -1)
worker_pids=()
for w in 1 2; do
  "${VIGIL_WORKER:-$build/worker/vigil-worker}" --server "$addr" --threads 1 --name "w$w" --map-path "$maps" \
    > "$tmp/w$w.log" 2>&1 &
  worker_pids+=($!)
done
t2=$(now)
id=$("$build/client/vigil" submit "${spec[@]}" --watch --server "$addr" 2> "$tmp/watch.log" | tail -n 1)
t3=$(now)
service_s=$(calc "$t3 - $t2")
# CPU seconds (user + system) each process spent so far: where the service's
# time went besides the trials.
cpu() { awk -v hz="$(getconf CLK_TCK)" '{printf "%.1f", ($14 + $15) / hz}' "/proc/$1/stat"; }
vigild_cpu=$(cpu "$vigild_pid")
workers_cpu="$(cpu "${worker_pids[0]}") + $(cpu "${worker_pids[1]}")"
"$build/client/vigil" export "$id" --out "$tmp/service.csv" --server "$addr"

same=$(python3 - "$tmp/local.csv" "$tmp/service.csv" <<'PY'
import csv, sys
def rows(p):
    with open(p) as f:
        return sorted((r["index"], tuple(sorted(r.items()))) for r in csv.DictReader(f))
a, b = rows(sys.argv[1]), rows(sys.argv[2])
print(f"{len(a)} local, {len(b)} served, identical: {a == b}")
PY
)
echo "local (1 process, 2 threads): ${local_s} s"
echo "service (vigild + 2 workers of 1 thread): ${service_s} s"
echo "efficiency: $(calc "$local_s / $service_s")"
echo "CPU during the service run: vigild ${vigild_cpu} s, workers ${workers_cpu} s"
echo "tables: $same"
