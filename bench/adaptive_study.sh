#!/usr/bin/env bash
# The adaptive-roles study of docs/ADAPTIVE.md through the service: the
# `adaptive` preset submitted to a real vigild with 2 one-thread workers
# (`vigil submit --watch`, timed from submit to done), its trial table
# exported (`vigil export`), then `vigil report`, whose adaptive.html /
# adaptive.json hold the study. The load average before and after goes
# into OUT_DIR/adaptive.time with the time.
#
#   [BOOTSTRAP=1000] [PRESET=adaptive] [SPEC=file.json] [SPLIT=1] [REPEATS=N] bash bench/adaptive_study.sh OUT_DIR [BUILD_DIR]
#
# SPEC runs a spec file instead of the preset (a smaller sweep to try the
# script). SPLIT=1 submits one sweep per variant of the spec (the variant's
# lists as grid axes, its single values fixed), all at once, and joins
# their tables: the same trials with the same seeds, for a vigild older
# than variants. REPEATS: the spec with that many repeats instead of its
# own (the preset's 5), for a quicker or a steadier run. A CSV already in OUT_DIR is not run again: only the
# report is rewritten. About 400,000 trials: run it with `nice -n 19` on a
# shared machine.
set -euo pipefail
if [[ ${1:-} == -h || ${1:-} == --help || $# -lt 1 ]]; then
  sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'
  [[ $# -ge 1 ]] && exit 0 || exit 2
fi
out=$(mkdir -p "$1" && cd "$1" && pwd)
[[ -n ${SPEC:-} ]] && SPEC=$(realpath "$SPEC")
cd "$(dirname "$0")/.."
build="${2:-build}"
preset=${PRESET:-adaptive}
bootstrap=${BOOTSTRAP:-1000}
maps=../shared/maps/patrolling_sim
csv=$out/$preset.csv
file=${SPEC:-presets/$preset.json}
spec=(--preset "$preset")
[[ -n ${SPEC:-} ]] && spec=("$SPEC")

if [[ ! -s $csv ]]; then
  tmp=$(mktemp -d)
  trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
  if [[ -n ${REPEATS:-} ]]; then
    jq --argjson r "$REPEATS" '.repeats = $r' "$file" > "$tmp/spec.json"
    file=$tmp/spec.json
    spec=("$file")
  fi
  "$build/server/vigild" --db "$tmp/v.db" --listen 127.0.0.1:0 --http-listen '' --maps "$maps" \
    > "$tmp/vigild.log" 2>&1 &
  for _ in $(seq 100); do grep -q "^listening on" "$tmp/vigild.log" && break; sleep 0.1; done
  addr=$(sed -n 's/^listening on //p' "$tmp/vigild.log" | head -1)
  [[ -n $addr ]] || { cat "$tmp/vigild.log" >&2; exit 1; }
  for w in 1 2; do
    "$build/worker/vigil-worker" --server "$addr" --threads 1 --name "w$w" --map-path "$maps" \
      > "$tmp/w$w.log" 2>&1 &
  done
  load_before=$(cut -d' ' -f1-3 /proc/loadavg)
  t0=$(date +%s.%N)
  if [[ -n ${SPLIT:-} ]]; then
    ids=()
    for i in $(seq 0 $(($(jq '.variants | length' "$file") - 1))); do
      jq --argjson i "$i" '.variants[$i] as $v | del(.variants) | .name += "-\($i)"
        | reduce ($v | to_entries[]) as $e (.; if ($e.value | type) == "array" then .grid[$e.key] = $e.value
                                                else .fixed[$e.key] = $e.value end)' "$file" > "$tmp/part$i.json"
      ids+=("$("$build/client/vigil" submit "$tmp/part$i.json" --server "$addr" 2>> "$tmp/watch.log" | tail -n 1)")
    done
    for id in "${ids[@]}"; do "$build/client/vigil" watch "$id" --server "$addr" 2>> "$tmp/watch.log"; done
  else
    ids=("$("$build/client/vigil" submit "${spec[@]}" --watch --server "$addr" 2> "$tmp/watch.log" | tail -n 1)")
  fi
  t1=$(date +%s.%N)
  load_after=$(cut -d' ' -f1-3 /proc/loadavg)
  # The workers' CPU seconds: what the run would take on 2 idle cores.
  cpu=0
  for pid in $(jobs -p); do
    [[ $(cat "/proc/$pid/comm" 2>/dev/null) == vigil-worker ]] || continue
    cpu=$(awk -v hz="$(getconf CLK_TCK)" -v c="$cpu" '{printf "%.1f", c + ($14 + $15) / hz}' "/proc/$pid/stat")
  done
  for q in "${!ids[@]}"; do
    "$build/client/vigil" export "${ids[$q]}" --out "$tmp/t$q.csv" --server "$addr"
    if [[ $q == 0 ]]; then cat "$tmp/t$q.csv"; else tail -n +2 "$tmp/t$q.csv"; fi
  done > "$csv.part"
  mv "$csv.part" "$csv"
  awk -v p="$preset" -v n="$(($(wc -l <"$csv") - 1))" -v a="$t0" -v b="$t1" -v lb="$load_before" -v la="$load_after" \
    -v cpu="$cpu" 'BEGIN { printf "%s: %d trials through vigild + 2 one-thread workers in %.1f s (workers: %s CPU s); load average %s before, %s after\n", p, n, b - a, cpu, lb, la }' |
    tee "$out/$preset.time"
fi
/usr/bin/time -f "vigil report: %e s, %M KiB" "$build/client/vigil" report "$csv" --out "$out/report" \
  --bootstrap "$bootstrap" --threads 2
