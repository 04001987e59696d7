#!/usr/bin/env bash
# One shard of a torsio dataset per Slurm array task (README, "Running at scale").
#   sbatch --array=1-N [--cpus-per-task=C] datasets/slurm/generate.sbatch SPEC OUT [TORSIO]
# Task K of N writes OUT/shard-K (torsio dataset generate SPEC --shard K/N -j C); a task that
# is run again (requeue, resubmission) resumes its shard. Join the shards afterwards with
#   torsio dataset merge OUT/merged OUT/shard-*      (or datasets/slurm/submit.sh does both)
# The array must be 1-N: the task's index is its shard number, the array's size N.
#SBATCH --job-name=torsio-dataset
#SBATCH --output=torsio-dataset-%A_%a.out
set -euo pipefail
spec=${1:?usage: sbatch --array=1-N generate.sbatch SPEC OUT [TORSIO]}
out=${2:?usage: sbatch --array=1-N generate.sbatch SPEC OUT [TORSIO]}
torsio=${3:-torsio}
k=${SLURM_ARRAY_TASK_ID:?not running as a Slurm array task}
n=${SLURM_ARRAY_TASK_COUNT:?not running as a Slurm array task}
[ "${SLURM_ARRAY_TASK_MIN:-1}" = 1 ] || { echo "generate.sbatch: the array must be 1-N" >&2; exit 2; }
mkdir -p "$out"
rc=0
"$torsio" dataset generate "$spec" -o "$out/shard-$k" --shard "$k/$n" -j "${SLURM_CPUS_PER_TASK:-1}" || rc=$?
# Exit 1 with nothing pending means scenarios failed and are recorded with their reasons in the
# manifest: the shard is complete, so the merge may go on.
if [ "$rc" = 1 ] && grep -q '"pending":[[:space:]]*0' "$out/shard-$k/manifest.json" 2>/dev/null; then
    echo "generate.sbatch: shard $k/$n complete with recorded failures" >&2
    rc=0
fi
exit "$rc"
