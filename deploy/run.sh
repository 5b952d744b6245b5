#!/usr/bin/env bash
# The main job: install, build, then run the service on this machine —
# vigild on the SQLite file var/vigil.db, two vigil-worker processes — submit
# the `demo` preset, show its progress, print the aggregated results (Pareto
# front and knee per PM), and keep serving until Ctrl-C.
#
#   bash deploy/run.sh          # keeps serving; Ctrl-C stops vigild and the workers
#   bash deploy/run.sh --once   # stops everything after printing the results
#
# VIGIL_LISTEN (default 127.0.0.1:50051) sets the gRPC address and
# VIGIL_HTTP_LISTEN (default 127.0.0.1:8080) the REST/JSON API's. A bearer
# token is made once in var/token (mode 600) and required of every call;
# the workers and the CLI read it through VIGIL_TOKEN_FILE. vigild reads
# patrolling_sim's maps (Cumberland among them) from ../shared/maps when that
# folder exists beside the checkout; VIGIL_MAP_PATH adds others. The workers
# need only the server and the token: they fetch the maps from vigild and
# keep them in var/worker-maps.
set -euo pipefail
cd "$(dirname "$0")/.."

once=false
[ "${1:-}" = "--once" ] && once=true

bash deploy/build.sh vigil vigild vigil-worker

listen="${VIGIL_LISTEN:-127.0.0.1:50051}"
http_listen="${VIGIL_HTTP_LISTEN:-127.0.0.1:8080}"
mkdir -p var
if [ ! -s var/token ]; then
  (umask 077 && od -An -tx1 -N24 /dev/urandom | tr -d ' \n' > var/token)
fi
export VIGIL_TOKEN_FILE="$PWD/var/token"
maps=()
shared="$(cd .. && pwd)/shared/maps/patrolling_sim"
[ -d "$shared" ] && maps=(--maps "$shared")
mkdir -p var/run
pids=()
stop() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap 'stop; exit 130' INT TERM

build/server/vigild --db var/vigil.db --listen "$listen" --http-listen "$http_listen" "${maps[@]}" \
  > var/run/vigild.log 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  grep -q "listening on" var/run/vigild.log 2>/dev/null && break
  kill -0 "${pids[0]}" 2>/dev/null || { cat var/run/vigild.log; exit 1; }
  sleep 0.1
done
for w in 1 2; do
  build/worker/vigil-worker --server "$listen" --threads 1 --name "worker-$w" \
    --cache-dir var/worker-maps > "var/run/worker-$w.log" 2>&1 &
  pids+=($!)
done
echo "vigild on $listen, REST on http://$http_listen/api/v1 (database var/vigil.db, token in var/token), 2 workers; logs in var/run/"
echo "Dashboard: http://$http_listen/  (paste the token from var/token when it asks)"

export VIGIL_SERVER="$listen"
id=$(build/client/vigil submit --preset demo --watch | tail -n 1)
echo
build/client/vigil results "$id"
echo
echo "Sweep $id: 'vigil status $id', 'vigil export $id --out demo.csv', 'vigil list' (build/client/vigil)."
if $once; then
  stop
  exit 0
fi
echo "vigild keeps serving on $listen with 2 workers. Submit more with"
echo "  VIGIL_SERVER=$listen VIGIL_TOKEN_FILE=var/token build/client/vigil submit SPEC.json --watch"
echo "or over REST:"
echo "  curl -H \"Authorization: Bearer \$(cat var/token)\" http://$http_listen/api/v1/sweeps"
echo "or in a browser: http://$http_listen/ (token: var/token)."
echo "Stop everything with Ctrl-C."
wait
