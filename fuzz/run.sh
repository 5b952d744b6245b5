#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, build-fuzz/) and runs each one in turn
# for SECONDS (default 300), one at a time, from the committed seed corpus.
#
#   bash fuzz/run.sh [SECONDS] [--merge] [TARGET...]
#
# New inputs a run finds go to a scratch folder, var/fuzz/corpus/TARGET/,
# kept across runs and out of git; --merge also folds the ones that add
# coverage into fuzz/corpus/TARGET/ (then commit them by hand). A crash,
# leak or sanitizer report leaves its reproducer in var/fuzz/artifacts/ and
# makes the script fail. deploy/test.sh runs this for 15 s a target.
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_EACH=300
MERGE=0
TARGETS=()
for a in "$@"; do
  case "$a" in
    --merge) MERGE=1 ;;
    ''|*[!0-9]*) TARGETS+=("$a") ;;
    *) SECONDS_EACH="$a" ;;
  esac
done
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(map_yaml pgm patrol_graph map_scenario sweep_spec trial_csv rest_request)

export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(cd .. && pwd)}"
# These builds compile with -g, which ccache otherwise keys on the build
# folder's absolute path: without it a clone in another folder (CI's)
# compiles everything again. The cost: a report's file paths may name the
# folder that first compiled an unchanged file.
export CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
cmake -S . -B build-fuzz -DVIGIL_FUZZ=ON -DVIGIL_WERROR=ON -DCMAKE_CXX_COMPILER=clang++ \
      -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz -j "${VIGIL_JOBS:-$(nproc)}" --target "${TARGETS[@]/%/_fuzz}"

mkdir -p var/fuzz/artifacts
failed=()
for t in "${TARGETS[@]}"; do
  scratch="var/fuzz/corpus/$t"
  mkdir -p "$scratch"
  log="var/fuzz/$t.log"
  echo "fuzz: $t for ${SECONDS_EACH}s (log $log)"
  # The first folder receives new inputs; the committed seeds are only read.
  if build-fuzz/fuzz/${t}_fuzz -max_total_time="$SECONDS_EACH" -max_len=8192 -rss_limit_mb=2048 \
       -timeout=10 -print_final_stats=1 -artifact_prefix="var/fuzz/artifacts/${t}-" \
       "$scratch" "fuzz/corpus/$t" >"$log" 2>&1; then
    grep -E '^stat::number_of_executed_units|^Done ' "$log" | sed "s/^/fuzz: $t: /"
  else
    echo "fuzz: $t FAILED, see $log and var/fuzz/artifacts/:"
    grep -E 'ERROR|SUMMARY|runtime error|Test unit written' "$log" | head -10
    failed+=("$t")
  fi
  if [ "$MERGE" -eq 1 ]; then
    build-fuzz/fuzz/${t}_fuzz -merge=1 -max_len=8192 "fuzz/corpus/$t" "$scratch" >>"$log" 2>&1
  fi
done

if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in ${failed[*]}"
  exit 1
fi
echo "fuzz: ${#TARGETS[@]} targets, no findings"
