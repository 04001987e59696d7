#!/usr/bin/env bash
# The Slurm path for real: install Debian's slurm-wlm and munge if missing, start a one-node
# cluster on localhost as root without systemd (munged with a key from mungekey -c; slurmctld -i and
# slurmd with a slurm.conf of their own: proctrack/linuxproc, task/none, SlurmUser=root, own state
# and spool directories and ports), submit datasets/slurm/generate.sbatch for a small spec as a
# 4-task array with sbatch --wait, merge the shards, and compare byte for byte with a one-machine
# run. Stops what it started, by PID. Run by `./run slurm`; not part of the default tests.
#   tests/scale/slurm.sh [TORSIO]      (default: build/cli/torsio)
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
torsio=$(realpath "${1:-$here/build/cli/torsio}")
spec=$here/datasets/specs/small.json
t0=$(date +%s.%N)
[ -x "$torsio" ] || { echo "slurm.sh: $torsio not built (./run build)" >&2; exit 2; }
[ "$(id -u)" = 0 ] || { echo "slurm.sh: runs the daemons as root; run it as root" >&2; exit 2; }

missing=()
for p in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "slurm.sh: installing ${missing[*]}" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

w=$(mktemp -d /tmp/torsio-slurm.XXXXXX)
chmod 755 "$w" # munged wants the path to its socket searchable by all
pids=()
cleanup() {
    local p
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
    if [ "${keep:-0}" = 1 ]; then echo "slurm.sh: logs kept in $w" >&2; else rm -rf "$w"; fi
}
trap cleanup EXIT
keep=1 # until the end: keep the logs of a failure

mkdir -p "$w/munge" "$w/sock" "$w/state" "$w/spool" "$w/log" "$w/data"
chmod 700 "$w/munge"
chmod 755 "$w/sock"
mungekey -c -k "$w/munge/munge.key"
munged -F --key-file="$w/munge/munge.key" --socket="$w/sock/munge.socket" \
    --pid-file="$w/munge/munged.pid" --log-file="$w/log/munged.log" \
    --seed-file="$w/munge/seed" >"$w/log/munged.out" 2>&1 &
pids+=($!)

# free TCP ports for slurmctld and slurmd (not the defaults: another cluster may run here)
port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
pc=$(port) pd=$(port)
while [ "$pd" = "$pc" ]; do pd=$(port); done
cpus=$(nproc)
host=$(hostname -s)
cat > "$w/slurm.conf" <<CONF
ClusterName=torsiotest
SlurmctldHost=$host
SlurmctldPort=$pc
SlurmdPort=$pd
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$w/sock/munge.socket
CredType=cred/munge
StateSaveLocation=$w/state
SlurmdSpoolDir=$w/spool
SlurmctldPidFile=$w/slurmctld.pid
SlurmdPidFile=$w/slurmd.pid
SlurmctldLogFile=$w/log/slurmctld.log
SlurmdLogFile=$w/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$w/slurm.conf
slurmctld -D -i -f "$SLURM_CONF" >"$w/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$w/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 1 60); do
    state=$(timeout 5 sinfo -h -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.5
done
[ "$state" = idle ] || { echo "slurm.sh: the node did not come up (state '$state'); logs in $w/log" >&2; exit 1; }
t1=$(date +%s.%N)

# the array: 4 shards, one CPU each; sbatch --wait returns when every task has ended
sbatch --wait --quiet --array=1-4 --cpus-per-task=1 --chdir="$w/data" \
    "$here/datasets/slurm/generate.sbatch" "$spec" "$w/data" "$torsio"
t2=$(date +%s.%N)
"$torsio" dataset merge "$w/data/merged" "$w/data"/shard-{1,2,3,4} >/dev/null
"$torsio" dataset verify "$w/data/merged" >/dev/null
"$torsio" dataset generate "$spec" -o "$w/data/one" -j "$cpus" >/dev/null
diff -r "$w/data/one" "$w/data/merged" >/dev/null ||
    { echo "slurm.sh: FAIL: the merged Slurm shards differ from the one-machine run" >&2; exit 1; }
n=$(find "$w/data/merged" -type f | wc -l)
t3=$(date +%s.%N)
keep=0
printf 'slurm.sh: PASS: 4-task array merged = one-machine run, %d files byte for byte\n' "$n"
awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" 'BEGIN { printf "slurm.sh: wall %.1f s (cluster start %.1f s, sbatch --wait %.1f s, merge + one-machine run + compare %.1f s)\n", d - a, b - a, c - b, d - c }'
