#!/bin/bash
# vigil-workers.sbatch: vigil-workers on a Slurm allocation, one per node.
#
#   VIGIL_SERVER=head.example.org:50051 VIGIL_TOKEN_FILE=$HOME/.vigil/token \
#     sbatch --nodes=4 --cpus-per-task=32 --time=12:00:00 deploy/slurm/vigil-workers.sbatch
#   sbatch --array=0-15 --cpus-per-task=8 deploy/slurm/vigil-workers.sbatch   # or 16 one-node jobs
#
# Workers only pull: they claim trials from vigild, fetch the maps they lack
# from it (checked by hash), report results and exit. So a job needs nothing
# but vigild's address and the token, and any number of jobs may serve the
# same sweep; a job that ends early loses no result, its trials go to the
# others. Submit the sweep first: with --once (the default here) a worker
# that finds nothing queued exits, so the allocation is not held idle.
#
# Stopping. `#SBATCH --signal=TERM@300` has Slurm send SIGTERM to the job's
# steps (the workers themselves, not this shell) 300 s before the time limit.
# A worker's first SIGTERM stops its claims, releases the trials it has not
# started to the queue, finishes the running ones, reports them and exits 0;
# srun then returns 0 and the job ends COMPLETED before its limit. Make the
# 300 at least your longest trial plus a minute (Slurm may signal up to 60 s
# early). Not `B:TERM`: that signals only this shell, whose death ends the
# job and leaves the workers Slurm's KillWait to finish.
# `scancel JOB` sends the workers SIGTERM too, and SIGKILL KillWait seconds
# later (slurm.conf, default 30 s); `scancel --signal=TERM JOB` sends only
# the SIGTERM, so the workers finish whatever the KillWait. A trial killed
# mid-run is not lost either: its lease expires and another worker runs it.
#
# Environment (sbatch passes the submitting shell's environment to the job):
#   VIGIL_SERVER       vigild's gRPC address HOST:PORT, reachable from the nodes (required)
#   VIGIL_TOKEN_FILE   the file holding vigild's token, on a file system the nodes see
#                      (required unless VIGIL_TOKEN is set; a file keeps the token out of
#                      the job's recorded environment)
#   VIGIL_WORKER_BIN   the vigil-worker binary (default: vigil-worker on PATH)
#   VIGIL_CACHE_DIR    keep maps fetched from vigild there (e.g. node-local scratch)
#   VIGIL_TLS_CA       vigild's CA certificate, for a TLS vigild (read by the worker)
#   VIGIL_WORKER_ONCE  0: keep asking for trials until the time limit (default 1: exit
#                      when nothing is queued)
# Arguments after the script's name go to vigil-worker as they are
# (e.g. `--log-level debug`). Threads per worker: --cpus-per-task.
#
#SBATCH --job-name=vigil-workers
#SBATCH --nodes=1
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=1
#SBATCH --signal=TERM@300
#SBATCH --output=%x-%j.out
set -u

fail() { echo "vigil-workers: $*" >&2; exit 2; }

[ -n "${VIGIL_SERVER:-}" ] || fail "set VIGIL_SERVER to vigild's gRPC address HOST:PORT"
if [ -n "${VIGIL_TOKEN_FILE:-}" ]; then
  [ -r "$VIGIL_TOKEN_FILE" ] || fail "VIGIL_TOKEN_FILE=$VIGIL_TOKEN_FILE: no such readable file on $(hostname)"
elif [ -z "${VIGIL_TOKEN:-}" ]; then
  fail "set VIGIL_TOKEN_FILE to the file holding vigild's token"
fi
worker_bin="${VIGIL_WORKER_BIN:-vigil-worker}"
command -v "$worker_bin" >/dev/null || fail "VIGIL_WORKER_BIN=$worker_bin: not found (set it, or put vigil-worker on PATH)"
[ -n "${SLURM_JOB_ID:-}" ] || fail "not inside a Slurm job: submit this script with sbatch"

threads="${SLURM_CPUS_PER_TASK:-1}"
args=(--server "$VIGIL_SERVER" --threads "$threads")
[ "${VIGIL_WORKER_ONCE:-1}" = 0 ] || args+=(--once)
[ -z "${VIGIL_CACHE_DIR:-}" ] || args+=(--cache-dir "$VIGIL_CACHE_DIR")
# The name `vigil workers` and the trial table show: the job as squeue
# names it (12345, or 12345_7 in an array), the task and its node.
job="${SLURM_JOB_ID}"
[ -z "${SLURM_ARRAY_JOB_ID:-}" ] || job="${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"

echo "vigil-workers: job $job on ${SLURM_JOB_NODELIST:-?}: one $worker_bin per node, $threads thread(s) each, server $VIGIL_SERVER"
# One task per node. The task execs the worker, so Slurm's signals reach it
# directly (no shell in between); SLURM_PROCID and SLURMD_NODENAME are the
# task's own.
VIGIL_SLURM_JOB="$job" srun --ntasks-per-node=1 --cpus-per-task="$threads" --kill-on-bad-exit=0 \
  /bin/sh -c 'exec "$0" --name "slurm-$VIGIL_SLURM_JOB-$SLURM_PROCID@$SLURMD_NODENAME" "$@"' \
  "$worker_bin" "${args[@]}" "$@"
rc=$?
echo "vigil-workers: job $job: the workers exited, srun $rc"
exit "$rc"
