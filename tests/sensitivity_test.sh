#!/usr/bin/env bash
# bench/sensitivity.sh on a tiny sweep (Cumberland N = 2, 700 steps, one
# repeat): every alternative gets its spec (the base + one fixed override),
# trial table and findings table (seeds show the override reached every
# trial); the summary names each alternative and
# reports a flip it is given; a bad alternative fails naming the parameter.
# Usage: sensitivity_test.sh VIGIL_BINARY SHARED_MAPS_DIR PROJECT_MAPS_DIR
set -euo pipefail
vigil=$1
export VIGIL_MAP_PATH=$2:$3
here=$(cd "$(dirname "$0")" && pwd)
script=$here/../bench/sensitivity.sh
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cat >"$tmp/tiny.json" <<'JSON'
{"name": "tiny", "base_seed": 7, "repeats": 3,
 "maps": [{"map": "cumberland", "n": [2], "sources": ["open"]}],
 "grid": {"k": "all", "algorithm": ["pso", "ecoli"], "pm": [true, false]},
 "fixed": {"steps": 700}}
JSON
VIGIL=$vigil SPEC=$tmp/tiny.json REPEATS=1 THREADS=2 BOOTSTRAP=50 \
  bash "$script" "$tmp/out" default default_b never=stand_still:never >"$tmp/log" 2>&1 ||
  { cat "$tmp/log"; fail "the study did not run"; }

for d in default default_b never; do
  [[ -s $tmp/out/$d/comparison.json ]] || fail "$d: no comparison.json"
  rows=$(($(wc -l <"$tmp/out/$d/trials.csv") - 1))
  [[ $rows -eq 12 ]] || fail "$d: $rows trials, want 12 (k 0..2 x 2 algorithms x 2 PM x 1 repeat)"
done
jq -e '.fixed.stand_still == "never" and .repeats == 1 and .fixed.steps == 700' "$tmp/out/never/spec.json" >/dev/null ||
  fail "never/spec.json is not the base spec + stand_still: never"
jq -e '.base_seed == 8' "$tmp/out/default_b/spec.json" >/dev/null || fail "default_b must use base_seed + 1"
# The override reached the trials: stand_still is not a CSV column (a late
# parameter, core/trial_params.h) but enters the seed when not the default,
# so every trial's seed differs from the default's, row for row.
seeds() { cut -d, -f9 "$1" | tail -n +2; }
[[ -z $(comm -12 <(seeds "$tmp/out/never/trials.csv" | sort) <(seeds "$tmp/out/default/trials.csv" | sort)) ]] ||
  fail "never: some trials have the default model's seed (the override did not reach them)"
[[ -z $(comm -12 <(seeds "$tmp/out/default_b/trials.csv" | sort) <(seeds "$tmp/out/default/trials.csv" | sort)) ]] ||
  fail "default_b: some trials share the default's seeds"
grep -q '^### Unit: trial' "$tmp/out/summary.md" || fail "summary has no trial-unit table"
grep -q '^- `never` flips:' "$tmp/out/summary.md" || fail "summary does not name the alternative"

# A flip the summary must report: the default's PM-true knee, changed.
mkdir -p "$tmp/out/fake"
jq '(.claims[] | select(.id == "pm_true.knee") | .vigil.trial.value) |= "ECOLI Nowhere"' \
  "$tmp/out/default/comparison.json" >"$tmp/out/fake/comparison.json"
cp "$tmp/out/default/comparison.json" "$tmp/out/default_b/comparison.json"  # no noise
python3 "$here/../bench/sensitivity_summary.py" "$tmp/out" >"$tmp/summary.md"
grep -q '^- `fake` flips: `pm_true.knee`$' "$tmp/summary.md" || { cat "$tmp/summary.md"; fail "the changed knee is not a flip"; }

# A bad alternative fails and names the parameter.
if VIGIL=$vigil SPEC=$tmp/tiny.json REPEATS=1 bash "$script" "$tmp/bad" bad=stand_still:sometimes >"$tmp/log" 2>&1; then
  fail "stand_still = sometimes was accepted"
fi
grep -q 'stand_still' "$tmp/log" || { cat "$tmp/log"; fail "the error does not name stand_still"; }
echo "sensitivity_test: ok"
