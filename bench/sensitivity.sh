#!/usr/bin/env bash
# The sensitivity study of docs/REPRODUCTION.md ("Which model choices decide
# the findings"): for each alternative reading of a model choice the paper
# leaves open, the paper preset with that one choice changed (a spec = the
# preset + one `fixed` override), run on this machine, and `vigil report`'s
# findings table (comparison.json). Then a summary table of which findings
# keep their verdict and which flip against the default model.
#
# CPU is scarce, so every configuration of the preset is kept (the knees are
# computed over the same grid) but with fewer repeats (REPEATS, default 2:
# repeats 0..REPEATS-1, which for the default model are exactly those trials of
# the full preset).
#
# Usage: bench/sensitivity.sh OUT_DIR [ALT ...]
#   ALT is name=param:value (e.g. inertia09=inertia:0.9), "default",
#   "default_b" (the default model with base_seed + 1: the resampling noise
#   the summary measures flips against); none given: all built-in ones below.
#   A folder that already has comparison.json is kept (resumable; and a
#   default/ made some other way, e.g. filtered from a full sweep, is used).
# Env: VIGIL (the vigil binary; default build/client/vigil), VIGIL_MAP_PATH
#   (default: ../shared/maps/patrolling_sim beside the checkout), SPEC (a spec
#   file to start from instead of the paper preset), REPEATS (5), THREADS
#   (2), BOOTSTRAP (1000 resamples; the report's knee and front rates).
set -euo pipefail

out=${1:?usage: bench/sensitivity.sh OUT_DIR [ALT ...]}
shift
vigil=${VIGIL:-build/client/vigil}
repeats=${REPEATS:-5}
threads=${THREADS:-2}
bootstrap=${BOOTSTRAP:-1000}
# patrolling_sim's maps from ../shared beside the checkout, as the README says,
# unless VIGIL_MAP_PATH says otherwise.
checkout=$(cd "$(dirname "$0")/.." && pwd)
if [[ -z ${VIGIL_MAP_PATH:-} && -d $checkout/../shared/maps/patrolling_sim ]]; then
  export VIGIL_MAP_PATH=$checkout/../shared/maps/patrolling_sim:$checkout/maps
fi

builtin=(
  default default_b
  inertia05=inertia:0.5 inertia09=inertia:0.9
  psoperiod2=pso_period:2 psoperiod10=pso_period:10
  ecoliperiod2=ecoli_period:2 ecoliperiod10=ecoli_period:10
  visit025=visit_radius:0.25 visit1=visit_radius:1
  repradius1=repulsion_radius:1 repradius4=repulsion_radius:4
  repcutoff40=repulsion_cutoff:-40 repcutoff20=repulsion_cutoff:-20
  standstill_outweighs=stand_still:outweighs standstill_never=stand_still:never
  ecolifirst_random=ecoli_first_heading:random
  return_path=return_target:path
)
if [[ $# -eq 0 ]]; then set -- "${builtin[@]}"; fi

mkdir -p "$out"
if [[ -n ${SPEC:-} ]]; then preset=$(cat "$SPEC"); else preset=$("$vigil" sweep preset paper); fi
for alt in "$@"; do
  name=${alt%%=*}
  if [[ $alt == default ]]; then
    spec=$(jq --argjson r "$repeats" '.repeats = $r | .name = "sens-default"' <<<"$preset")
  elif [[ $alt == default_b ]]; then
    spec=$(jq --argjson r "$repeats" '.repeats = $r | .name = "sens-default_b" | .base_seed += 1' <<<"$preset")
  else
    if [[ $alt != *=*:* ]]; then
      echo "sensitivity.sh: '$alt' is not default, default_b or name=param:value" >&2
      exit 2
    fi
    kv=${alt#*=}
    param=${kv%%:*}
    value=${kv#*:}
    # Numbers stay JSON numbers, words strings (SetTrialParam reads both).
    spec=$(jq --argjson r "$repeats" --arg p "$param" --arg v "$value" --arg n "sens-$name" \
      '.repeats = $r | .name = $n | .fixed[$p] = ($v | (tonumber? // .))' <<<"$preset")
  fi
  if [[ -s $out/$name/comparison.json ]]; then
    echo "$name: done before, kept"
    continue
  fi
  mkdir -p "$out/$name"
  printf '%s\n' "$spec" >"$out/$name/spec.json"
  start=$(date +%s)
  "$vigil" sweep run "$out/$name/spec.json" --out "$out/$name/trials.csv" --threads "$threads" --quiet
  mid=$(date +%s)
  "$vigil" report "$out/$name/trials.csv" --out "$out/$name" --bootstrap "$bootstrap" --threads "$threads" >/dev/null
  end=$(date +%s)
  echo "$name: $((mid - start)) s trials, $((end - mid)) s report" | tee -a "$out/times.txt"
done

# Summary: each finding's verdict per alternative, marked where it differs
# from the default model's.
python3 "$(dirname "$0")/sensitivity_summary.py" "$out" >"$out/summary.md"
echo "wrote $out/summary.md"
