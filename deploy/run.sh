#!/usr/bin/env bash
# The main job. Until the service exists (issue 5) this builds vigil and runs
# a real demonstration of the simulation core: it loads every map on the map
# path, computes the signal map of each of the office map's three sources,
# writes them as heat-map images and CSV under var/demo/, runs one trial with
# telemetry, runs the demo sweep and prints the paper's analysis of it.
#
# patrolling_sim's maps (Cumberland among them) are found in ../shared/maps
# when that folder exists beside the checkout; set VIGIL_MAP_PATH to point
# elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."

bash deploy/build.sh vigil

shared="$(cd .. && pwd)/shared/maps/patrolling_sim"
if [ -d "$shared" ]; then
  export VIGIL_MAP_PATH="${VIGIL_MAP_PATH:+$VIGIL_MAP_PATH:}$shared"
fi

out=var/demo
mkdir -p "$out"
echo
echo "== maps on the map path"
build/client/vigil maps || true
for source in open corner obstructed; do
  echo
  echo "== office map, source '$source'"
  build/client/vigil signal --map office --source "$source" \
    --out "$out/office-$source.png" --csv "$out/office-$source.csv"
done
if [ -d "$shared" ]; then
  echo
  echo "== cumberland map, source 'obstructed'"
  build/client/vigil signal --map cumberland --source obstructed \
    --out "$out/cumberland-obstructed.png" --csv "$out/cumberland-obstructed.csv"
fi
echo
echo "== one trial: office, N = 12, k = 6 searchers, HC-PSO, 4 m range, PM true"
build/client/vigil sim --map office --n 12 --k 6 --algorithm hcpso --comm-range 4 --pm true \
  --seed 1 --telemetry "$out/office-trial.csv" > "$out/office-trial.json"
grep -E '"(idleness|ttf|found|found_by|search_steps)"' "$out/office-trial.json"
if [ -d "$shared" ]; then
  echo
  echo "== the demo sweep (252 trials on Cumberland) and the paper's analysis of it"
  build/client/vigil sweep run --preset demo --out "$out/demo-trials.csv" --quiet
  build/client/vigil analyze "$out/demo-trials.csv"
fi
echo
echo "Heat maps and raw values are in $out/ (PNG to look at, CSV for pandas:"
echo "  pd.read_csv('$out/office-open.csv', comment='#', header=None)),"
echo "the trial's outcome in $out/office-trial.json and every step in $out/office-trial.csv."
