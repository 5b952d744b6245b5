#!/usr/bin/env bash
# deploy/slurm/vigil-workers.sbatch on a real Slurm cluster of one node,
# started here (CTest: slurm_deploy_test).
#
#   bash tests/slurm/run_test.sh REPO_DIR SHARED_MAPS_DIR VIGIL_CLI VIGILD VIGIL_WORKER
#
# 1. Installs Debian's slurm-wlm and munge when missing (needs root).
# 2. In a temporary folder: a munge key of its own and munged on a socket
#    there (--key-file, --socket; /etc/munge is not used), a generated
#    slurm.conf (this host as the one node with its real CPU count,
#    proctrack/linuxproc, task/none, select/cons_tres, SlurmUser=root,
#    AuthInfo=socket=<that socket>, state, spool, pid and log files in the
#    folder), slurmctld and slurmd in the foreground, each known by its pid.
#    Every Slurm command reads that file through SLURM_CONF; /etc/slurm is
#    not touched (checked at the end, with /etc/munge).
# 3. vigild on loopback; the demo sweep with one repeat (84 trials) and
#    2000x longer trials (4 M steps, ~0.6 s here), so that a job can be
#    cancelled midway and still hold a trial it has not finished when its
#    SIGTERM lands (at 400x, 0.12 s trials, the worker had finished the
#    trials the probe saw before scancel reached it).
#    The workers are started only by sbatch, through the script: an array
#    of 2 (A_0, A_1; one CPU each, so both CPUs are taken). Once A_0's
#    worker has finished a trial and holds two more, A_0 is scancel-ed
#    (rest_probe.py): its worker must get one SIGTERM, finish its running
#    trial, release the others and exit cleanly, and another worker must
#    finish those. Then job B, --time=1 and VIGIL_WORKER_ONCE=0 (it would
#    serve until its limit): the script's `--signal=TERM@300` must make its
#    worker stop and exit 0 before the limit, so B ends COMPLETED 0:0, not
#    TIMEOUT. A_1 ends COMPLETED 0:0 when nothing is left (--once).
#    Before all that, a job with a missing token file must fail (exit 2)
#    with an error naming VIGIL_TOKEN_FILE.
# 4. The sweep is done with no failure, one row per trial, and its export
#    equals `vigil sweep run` of the same spec in one process.
# Everything it started is stopped by pid at the end (jobs scancel-ed
# first), and the folder removed. Waits are on conditions, each with a
# deadline; nothing is skipped.
set -euo pipefail

if [ $# -ne 5 ]; then
  echo "usage: $0 REPO_DIR SHARED_MAPS_DIR VIGIL_CLI VIGILD VIGIL_WORKER" >&2
  exit 2
fi
repo=$(cd "$1" && pwd)
maps=$(cd "$2" && pwd)
cli=$(readlink -f "$3")
vigild_bin=$(readlink -f "$4")
worker_bin=$(readlink -f "$5")
script="$repo/deploy/slurm/vigil-workers.sbatch"
t0=$(date +%s.%N)

elapsed() { python3 -c "import sys; print(f'{float(sys.argv[1]) - float(sys.argv[2]):5.1f}')" "$(date +%s.%N)" "$t0"; }
log() { printf '[slurm-test %ss] %s\n' "$(elapsed)" "$*"; }
fail() { log "FAIL: $*"; exit 1; }

[ "$(id -u)" -eq 0 ] || fail "needs root (munged --force, slurmd as SlurmUser=root)"
for f in "$cli" "$vigild_bin" "$worker_bin"; do [ -x "$f" ] || fail "no binary at $f"; done
[ -f "$script" ] || fail "no batch script at $script"
[ -f "$maps/cumberland/cumberland.yaml" ] || fail "no patrolling_sim maps in $maps"

# ------------------------------------------------------------ packages
missing=()
for p in slurm-wlm munge; do
  [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" = "install ok installed" ] || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  log "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >/dev/null
  apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
fi

# System files the test must leave as they were.
etc_sum() { find /etc/slurm /etc/munge -type f -exec sha256sum {} + 2>/dev/null | LC_ALL=C sort; }
etc_before=$(etc_sum)
# slurmstepd processes are started by our slurmd; none may outlive the test.
steps_before=$(pgrep -x slurmstepd | LC_ALL=C sort | tr '\n' ' ' || true)

# ------------------------------------------------------------ cleanup
work=$(mktemp -d /tmp/vigil-slurm-test.XXXXXX)
chmod 755 "$work"
export SLURM_CONF="$work/slurm.conf"
munged_pid="" ctld_pid="" slurmd_pid="" vigild_pid=""
stop_pid() {  # stop_pid PID NAME: SIGTERM, then SIGKILL after 15 s.
  local pid=$1 name=$2
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || return 0
  kill -TERM "$pid" 2>/dev/null || true
  for _ in $(seq 150); do kill -0 "$pid" 2>/dev/null || return 0; sleep 0.1; done
  echo "slurm-test: $name (pid $pid) ignored SIGTERM; killing it" >&2
  kill -KILL "$pid" 2>/dev/null || true
}
cleanup() {
  local rc=$?
  set +e
  if [ $rc -ne 0 ]; then
    for f in "$work"/jobs/*.out "$work"/log/slurmctld.log "$work"/log/slurmd.log "$work"/vigild.log; do
      [ -f "$f" ] || continue
      echo "----- $f"; tail -n 25 "$f"
    done
  fi
  if [ -n "$ctld_pid" ] && kill -0 "$ctld_pid" 2>/dev/null; then
    # Our cluster's jobs only (SLURM_CONF): cancel them, wait for their steps.
    scancel --quiet --user=root 2>/dev/null
    for _ in $(seq 300); do
      [ -z "$(squeue -h -o %A 2>/dev/null)" ] && break
      sleep 0.2
    done
  fi
  stop_pid "$vigild_pid" vigild
  stop_pid "$slurmd_pid" slurmd
  stop_pid "$ctld_pid" slurmctld
  stop_pid "$munged_pid" munged
  # Steps that outlived slurmd: started by it, so ours.
  local steps_after left=""
  steps_after=$(pgrep -x slurmstepd | LC_ALL=C sort || true)
  for p in $steps_after; do
    case " $steps_before " in *" $p "*) ;; *) left="$left $p"; kill -KILL "$p" 2>/dev/null ;; esac
  done
  [ -z "$left" ] || { echo "slurm-test: slurmstepd left behind:$left (killed)" >&2; rc=1; }
  if [ "$(etc_sum)" != "$etc_before" ]; then
    echo "slurm-test: /etc/slurm or /etc/munge changed during the test" >&2; rc=1
  fi
  if [ "${VIGIL_SLURM_TEST_KEEP:-}" = 1 ]; then echo "slurm-test: kept $work" >&2; else rm -rf "$work"; fi
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# wait_for SECONDS WHAT COMMAND...: runs COMMAND until it succeeds.
wait_for() {
  local limit=$1 what=$2 deadline
  deadline=$(( $(date +%s) + $1 ))
  shift 2
  until "$@" >/dev/null 2>&1; do
    [ "$(date +%s)" -lt "$deadline" ] || fail "$what: not within $limit s"
    sleep 0.1
  done
}
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

# ------------------------------------------------------------ munge
mkdir -p "$work/munge" "$work/run" "$work/state" "$work/spool" "$work/log" "$work/jobs"
chmod 700 "$work/munge"
mungekey --create --keyfile="$work/munge/munge.key"
munge_socket="$work/run/munge.socket"
munged --foreground --force --socket="$munge_socket" --key-file="$work/munge/munge.key" \
  --pid-file="$work/run/munged.pid" --seed-file="$work/munge/munged.seed" \
  --log-file="$work/log/munged.log" >"$work/log/munged.out" 2>&1 &
munged_pid=$!
munge_ok() { munge --socket="$munge_socket" -n </dev/null | unmunge --socket="$munge_socket"; }
wait_for 20 "munged on $munge_socket" munge_ok
log "munged (pid $munged_pid) on $munge_socket, its own key"

# ------------------------------------------------------------ slurm
node=$(hostname -s)
cpus=$(nproc)
ctld_port=$(free_port)
slurmd_port=$(free_port)
while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(free_port); done
: >"$work/plugstack.conf"
cat >"$SLURM_CONF" <<EOF
# Generated by tests/slurm/run_test.sh: one node, this host.
ClusterName=vigiltest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
PlugStackConfig=$work/plugstack.conf
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
# SIGTERM, then SIGKILL this long after, at scancel or the time limit.
KillWait=30
ReturnToService=2
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=vigiltest Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i >"$work/log/slurmctld.out" 2>&1 &
ctld_pid=$!
ctld_up() { grep -q 'Running as primary controller' "$work/log/slurmctld.log"; }
wait_for 60 "slurmctld started" ctld_up
# Only now: a slurmd that finds no slurmctld retries its registration late.
slurmd -D >"$work/log/slurmd.out" 2>&1 &
slurmd_pid=$!
node_idle() { [ "$(sinfo -h -n "$node" -o %T)" = idle ]; }
wait_for 60 "node $node idle in sinfo" node_idle
log "slurmctld (pid $ctld_pid) and slurmd (pid $slurmd_pid): node $node, $cpus CPUs, idle"

# ------------------------------------------------------------ vigild
(umask 077 && od -An -tx1 -N24 /dev/urandom | tr -d ' \n' >"$work/token")
"$vigild_bin" --db "$work/vigil.db" --listen 127.0.0.1:0 --http-listen 127.0.0.1:0 --maps "$maps" \
  --token-file "$work/token" --lease-ms 10000 --max-trial-steps 10000000 >"$work/vigild.log" 2>&1 &
vigild_pid=$!
vigild_up() { grep -q '^listening on ' "$work/vigild.log" && grep -q '^rest api on ' "$work/vigild.log"; }
wait_for 30 "vigild listening" vigild_up
grpc=$(sed -n 's/^listening on //p' "$work/vigild.log" | head -n 1)
rest_addr=$(sed -n 's/^rest api on //p' "$work/vigild.log" | head -n 1)
rest_addr=${rest_addr#http://}
rest_addr=${rest_addr%%/*}
export VIGIL_SERVER="$grpc" VIGIL_TOKEN_FILE="$work/token" VIGIL_WORKER_BIN="$worker_bin"
unset VIGIL_TOKEN VIGIL_TLS_CA VIGIL_MAP_PATH VIGIL_CACHE_DIR VIGIL_WORKER_ONCE
log "vigild (pid $vigild_pid): gRPC $grpc, REST $rest_addr"

rest() { curl -fsS -H "Authorization: Bearer $(cat "$VIGIL_TOKEN_FILE")" "http://$rest_addr$1"; }
# json EXPR: evaluates EXPR on the JSON document on stdin (as `d`).
json() { python3 -c "import json,sys; d=json.load(sys.stdin); print($1)"; }
status_field() { "$cli" status "$1" --format json | json "d['$2']"; }
sweep_done() { [ "$(status_field "$1" state)" = "done" ]; }
job_field() { scontrol -o show job "$1" | tr ' ' '\n' | sed -n "s/^$2=//p"; }
job_state() { squeue -h -j "$1" -o %T 2>/dev/null; }
job_running() { [ "$(job_state "$1")" = RUNNING ]; }
job_gone() { [ -z "$(job_state "$1")" ]; }
worker_name() { echo "slurm-$1-0@$node"; }
# trials SWEEP FILTER: the trial table's rows that match FILTER (at most 1000).
trials() {
  rest "/api/v1/sweeps/$1/trials?page_size=1000&filter=$(python3 -c 'import sys, urllib.parse; print(urllib.parse.quote(sys.argv[1]))' "$2")"
}
trial_field() { rest "/api/v1/sweeps/$1/trials/$2" | json "d['trial'].get('$3')"; }

# ------------------------------------------------------------ the sweep
"$cli" sweep preset demo >"$work/demo.json"
python3 - "$work/demo.json" "$work/spec.json" <<'EOF'
import json, sys
spec = json.load(open(sys.argv[1]))
spec["name"] = "demo-slurm"
spec["repeats"] = 1
spec["fixed"]["steps"] = 2000 * spec["fixed"]["steps"]  # long enough to cancel a job midway
json.dump(spec, open(sys.argv[2], "w"), indent=1)
EOF
id=$("$cli" submit "$work/spec.json" | tail -n 1)
[[ "$id" =~ ^[0-9]+$ ]] || fail "submit printed '$id', not a sweep id"
total=$(status_field "$id" total)
log "sweep $id: the demo with $(json "d['fixed']['steps']" <"$work/spec.json") steps per trial, $total trials"

submit_jobs() { sbatch --parsable --output="$work/jobs/%x-%A_%a.out" "$@" "$script" | cut -d';' -f1; }
job_log() { ls "$work"/jobs/"$1"-"$2"_*.out; }

# ------------------------------------------------------------ a bad token file
# The script refuses it before starting anything, naming the variable.
bad=$(VIGIL_TOKEN_FILE="$work/no-such-token" submit_jobs --job-name=vigil-bad)
wait_for 60 "job $bad ended" job_gone "$bad"
grep -q "VIGIL_TOKEN_FILE=$work/no-such-token: no such readable file" "$(job_log vigil-bad "$bad")" ||
  { cat "$(job_log vigil-bad "$bad")"; fail "job $bad: no error naming VIGIL_TOKEN_FILE"; }
[ "$(job_field "$bad" JobState)" = FAILED ] && [ "$(job_field "$bad" ExitCode)" = 2:0 ] ||
  fail "job $bad with a bad token file ended $(job_field "$bad" JobState) $(job_field "$bad" ExitCode), not FAILED 2:0"
log "job $bad with a missing token file: FAILED 2:0, '$(cat "$(job_log vigil-bad "$bad")")'"

# ------------------------------------------------------------ job A: an array of 2
a=$(submit_jobs --array=0-1 --job-name=vigil-a)
log "sbatch --array=0-1 $script: job $a"
wait_for 60 "job ${a}_0 running" job_running "${a}_0"
wait_for 60 "job ${a}_1 running" job_running "${a}_1"
a0=$(worker_name "${a}_0")
a1=$(worker_name "${a}_1")

# A_0 midway: a trial done and two more leased (one running, the rest
# waiting); rest_probe.py cancels it the moment it sees that.
probe() { python3 "$repo/tests/slurm/rest_probe.py" "$@"; }
midway=$(probe midway "http://$rest_addr" "$VIGIL_TOKEN_FILE" "$id" "$a0" "${a}_0" 120) ||
  fail "worker $a0 was never midway (a trial done, two leased)"
read -r done_at_cancel _ held <<<"$midway"
log "scancel ${a}_0 midway: $done_at_cancel/$total done; $a0 held trials $held"

# ------------------------------------------------------------ job B: a time limit
b=$(VIGIL_WORKER_ONCE=0 submit_jobs --time=1 --job-name=vigil-b)
b_name=$(worker_name "$b")
log "sbatch --time=1 $script: job $b (runs once a CPU is free)"
wait_for 60 "job ${a}_0 gone from squeue" job_gone "${a}_0"
wait_for 160 "job $b ended" job_gone "$b"
b_out=$(job_log vigil-b "$b")
grep -q 'SIGTERM: finishing the running trials' "$b_out" || { cat "$b_out"; fail "job $b's worker got no SIGTERM before its time limit"; }
grep -q 'worker done:' "$b_out" || { cat "$b_out"; fail "job $b's worker did not finish cleanly"; }
grep -q "the workers exited, srun 0" "$b_out" || { cat "$b_out"; fail "job $b: srun did not return 0"; }
[ "$(job_field "$b" JobState)" = COMPLETED ] || fail "job $b ended $(job_field "$b" JobState), not COMPLETED"
[ "$(job_field "$b" ExitCode)" = 0:0 ] || fail "job $b exit code $(job_field "$b" ExitCode), not 0:0"
log "job $b: SIGTERM from --signal, its worker exited 0 after $(job_field "$b" RunTime) of its 1 min: COMPLETED 0:0 ($(grep -o 'worker done:.*' "$b_out"))"

# ------------------------------------------------------------ the end
wait_for 300 "sweep $id done" sweep_done "$id"
wait_for 60 "job ${a}_1 ended (--once)" job_gone "${a}_1"
sweep_secs=$(elapsed)
[ "$(status_field "$id" failed)" = 0 ] || fail "sweep $id has failed trials"
[ "$(status_field "$id" "done")" = "$total" ] || fail "sweep $id: $(status_field "$id" "done") of $total done"
[ "$(job_field "${a}_1" JobState)" = COMPLETED ] || fail "job ${a}_1 ended $(job_field "${a}_1" JobState), not COMPLETED"
[ "$(job_field "${a}_1" ExitCode)" = 0:0 ] || fail "job ${a}_1 exit code $(job_field "${a}_1" ExitCode), not 0:0"
[ "$(job_field "${a}_0" JobState)" = CANCELLED ] || fail "job ${a}_0 ended $(job_field "${a}_0" JobState), not CANCELLED"

# The cancelled job: its worker got one SIGTERM, finished its running
# trial within KillWait, released the rest, and exited through the normal
# path; trials it held were finished by others.
a0_out="$work/jobs/vigil-a-${a}_0.out"
grep -q 'SIGTERM: finishing the running trials' "$a0_out" || { cat "$a0_out"; fail "$a0 got no SIGTERM at scancel"; }
grep -q 'stopping at once' "$a0_out" && { cat "$a0_out"; fail "$a0 got a second signal at scancel"; }
grep -q 'released [0-9]* trial(s) unrun' "$a0_out" || { cat "$a0_out"; fail "$a0 released nothing at scancel"; }
grep -q 'worker done:' "$a0_out" || { cat "$a0_out"; fail "$a0 did not finish cleanly at scancel"; }
# shellcheck disable=SC2086
read -r not_done by_others < <(probe finished-by "http://$rest_addr" "$VIGIL_TOKEN_FILE" "$id" "$a0" $held)
[ "$not_done" -eq 0 ] || fail "$not_done of the trials $a0 held at scancel ($held) are not done"
[ "$by_others" -ge 1 ] || fail "none of the trials $a0 held at scancel ($held) was finished by another worker"
log "${a}_0: $(grep -o 'released [0-9]* trial(s) unrun' "$a0_out"), $(grep -o 'worker done:.*' "$a0_out"); of the $(wc -w <<<"$held") it held, $by_others finished by others"
done_by() { trials "$id" "worker=$1;state=done" | json "d['total_size']"; }
log "sweep $id done (at $sweep_secs s): $total trials, none failed; done by ${a}_0 $(done_by "$a0"), ${a}_1 $(done_by "$a1"), $b $(done_by "$b_name")"
[ $(( $(done_by "$a0") + $(done_by "$a1") + $(done_by "$b_name") )) -eq "$total" ] ||
  fail "the trials were not all done by the three Slurm jobs' workers"

# One result per trial, equal to one process's.
"$cli" export "$id" --out "$work/export.csv" >/dev/null 2>&1
rows=$(( $(wc -l <"$work/export.csv") - 1 ))
[ "$rows" -eq "$total" ] || fail "the export has $rows rows, not $total"
log "reference: vigil sweep run of the same spec in one process"
"$cli" sweep run "$work/spec.json" --out "$work/reference.csv" --map-path "$maps" >"$work/reference.log" 2>&1 ||
  { cat "$work/reference.log"; fail "vigil sweep run failed"; }
distinct=$(python3 -c 'import csv, sys; print(len({r["index"] for r in csv.DictReader(open(sys.argv[1]))}))' "$work/export.csv")
[ "$distinct" -eq "$total" ] || fail "the export has $distinct distinct trial indices, not $total"
[ "$(head -n 1 "$work/export.csv")" = "$(head -n 1 "$work/reference.csv")" ] || fail "the export's header differs from vigil sweep run's"
cmp -s <(tail -n +2 "$work/export.csv" | LC_ALL=C sort) <(tail -n +2 "$work/reference.csv" | LC_ALL=C sort) ||
  { diff <(LC_ALL=C sort "$work/export.csv") <(LC_ALL=C sort "$work/reference.csv") | head -5; fail "the export differs from vigil sweep run"; }
log "export equals vigil sweep run: $rows rows, one per trial$(cmp -s "$work/export.csv" "$work/reference.csv" && echo ', byte for byte')"

log "passed in $(elapsed) s"
echo "1 passed, 0 failed"
