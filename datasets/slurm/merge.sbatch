#!/usr/bin/env bash
# Merge the N shards of a dataset made by generate.sbatch into OUT/merged and verify it.
#   sbatch --dependency=afterok:JOBID datasets/slurm/merge.sbatch OUT N [TORSIO]
#SBATCH --job-name=torsio-dataset-merge
#SBATCH --output=torsio-dataset-merge-%j.out
set -euo pipefail
out=${1:?usage: merge.sbatch OUT N [TORSIO]}
n=${2:?usage: merge.sbatch OUT N [TORSIO]}
torsio=${3:-torsio}
shards=()
for k in $(seq 1 "$n"); do shards+=("$out/shard-$k"); done
"$torsio" dataset merge "$out/merged" "${shards[@]}"
"$torsio" dataset verify "$out/merged"
