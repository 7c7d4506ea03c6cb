#!/usr/bin/env bash
# A real Slurm on this machine: starts munge and a single-node Slurm (controller and node on
# localhost, no cgroups: process tracking by /proc, no task plugin, no accounting), submits the
# README's job array (scripts/slurm/sweep_array.sh, 16 shards) and its merge job
# (scripts/slurm/sweep_merge.sh, --dependency=afterok), waits for both, and checks that the
# merged runs.csv, summaries and figures are byte-identical to the unsharded sweep run here.
# Installs slurm-wlm and munge with apt when missing; stops every daemon it started.
# Run from the repository root as root (CI runs it through `make slurm-test`).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
SWEEP=${HWB_SWEEP:-scenarios/sweeps/paper_discharging_noisy.toml}
NAME=$(basename "$SWEEP" .toml)
HWB=$ROOT/target/release/hwb
[ -x "$HWB" ] || cargo build --release

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v sbatch >/dev/null \
    || ! command -v munged >/dev/null; then
    echo "slurm_test: installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

WORK=$(mktemp -d /tmp/hwb-slurm.XXXXXX)
# munged runs as the munge user and checks every directory on its paths.
chmod 755 "$WORK"
PIDS=()
cleanup() {
    # Only the daemons this script started.
    for p in "${PIDS[@]:-}"; do
        [ -n "$p" ] && kill "$p" 2>/dev/null || true
    done
    sleep 1
    for p in "${PIDS[@]:-}"; do
        [ -n "$p" ] && kill -9 "$p" 2>/dev/null || true
    done
    rm -rf "$WORK"
}
trap cleanup EXIT

# munge: its own key and socket under $WORK, so a system munge (if any) is left alone.
mkdir -p "$WORK/munge"
chown munge:munge "$WORK/munge" 2>/dev/null || true
chmod 755 "$WORK/munge"
MUNGE_SOCKET=$WORK/munge/munge.socket
dd if=/dev/urandom of="$WORK/munge/munge.key" bs=1024 count=1 status=none
chown munge:munge "$WORK/munge/munge.key" 2>/dev/null || true
chmod 400 "$WORK/munge/munge.key"
runuser -u munge -- /usr/sbin/munged --key-file="$WORK/munge/munge.key" --socket="$MUNGE_SOCKET" \
    --pid-file="$WORK/munge/munged.pid" --log-file="$WORK/munge/munged.log" --seed-file="$WORK/munge/seed"
for _ in $(seq 50); do [ -s "$WORK/munge/munged.pid" ] && break; sleep 0.1; done
PIDS+=("$(cat "$WORK/munge/munged.pid")")

HOST=$(hostname -s)
CPUS=$(nproc)
mkdir -p "$WORK/state" "$WORK/spool" "$WORK/log" "$WORK/out"
export SLURM_CONF=$WORK/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=hwbtest
SlurmctldHost=$HOST
SlurmctldPort=17817
SlurmdPort=17818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$MUNGE_SOCKET
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=600
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/log/slurmctld.log
SlurmdLogFile=$WORK/log/slurmd.log
NodeName=$HOST CPUs=$CPUS State=UNKNOWN
PartitionName=hwb Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
/usr/sbin/slurmctld -f "$SLURM_CONF"
/usr/sbin/slurmd -f "$SLURM_CONF"
for _ in $(seq 100); do [ -s "$WORK/slurmctld.pid" ] && [ -s "$WORK/slurmd.pid" ] && break; sleep 0.1; done
PIDS+=("$(cat "$WORK/slurmctld.pid")" "$(cat "$WORK/slurmd.pid")")
for _ in $(seq 100); do
    sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)' && break
    sleep 0.2
done
sinfo -h -o '%P %t %D %c' || { cat "$WORK/log/"*.log; exit 1; }

# The README's recipe: the array, then the merge after it.
export HWB_SWEEP=$SWEEP HWB_SWEEP_OUT=$WORK/out
ARRAY=$(sbatch --parsable --chdir="$ROOT" --output="$WORK/log/array-%A_%a.out" scripts/slurm/sweep_array.sh)
MERGE=$(sbatch --parsable --chdir="$ROOT" --output="$WORK/log/merge-%j.out" \
    --dependency=afterok:"$ARRAY" scripts/slurm/sweep_merge.sh)
echo "slurm_test: array job $ARRAY, merge job $MERGE"
for _ in $(seq 1800); do
    [ -z "$(squeue -h -j "$ARRAY,$MERGE" 2>/dev/null)" ] && break
    sleep 1
done
state() { scontrol show job "$1" | grep -oE 'JobState=[A-Z_]+' | sort | uniq -c; }
echo "array: $(state "$ARRAY" | tr '\n' ' ')"
echo "merge: $(state "$MERGE" | tr '\n' ' ')"
if state "$ARRAY" | grep -vq COMPLETED || state "$MERGE" | grep -vq COMPLETED; then
    tail -n 20 "$WORK/log/"*.out "$WORK/log/"*.log >&2 || true
    echo "slurm_test: a job did not complete" >&2
    exit 1
fi
SHARDS=$(find "$WORK/out/$NAME" -maxdepth 1 -type d -name 'shard_*_of_16' | wc -l)
[ "$SHARDS" -eq 16 ] || { echo "slurm_test: $SHARDS shards, expected 16" >&2; exit 1; }

# The same sweep unsharded, here; the merged outputs must be the same bytes.
"$HWB" sweep "$SWEEP" --out "$WORK/local" --quiet >/dev/null
(cd "$WORK/local/$NAME" && find . -type f | sort) > "$WORK/files"
[ -s "$WORK/files" ]
while read -r f; do
    cmp "$WORK/local/$NAME/$f" "$WORK/out/$NAME/$f" || { echo "slurm_test: $f differs" >&2; exit 1; }
done < "$WORK/files"
echo "slurm_test: 16 shards on Slurm, merged after them: $(wc -l < "$WORK/files") files byte-identical to the unsharded sweep"
