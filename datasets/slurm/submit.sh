#!/usr/bin/env bash
# Submit a dataset as an N-task Slurm array plus a merge job that runs when every task succeeded.
#   datasets/slurm/submit.sh SPEC OUT N [CPUS_PER_TASK] [TORSIO]
# OUT must be on a file system every node sees. Prints the two job ids.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
spec=$(realpath "${1:?usage: submit.sh SPEC OUT N [CPUS_PER_TASK] [TORSIO]}")
out=$(realpath -m "${2:?usage: submit.sh SPEC OUT N [CPUS_PER_TASK] [TORSIO]}")
n=${3:?usage: submit.sh SPEC OUT N [CPUS_PER_TASK] [TORSIO]}
cpus=${4:-1}
torsio=${5:-$(command -v torsio || echo torsio)}
mkdir -p "$out"
gen=$(sbatch --parsable --array=1-"$n" --cpus-per-task="$cpus" --chdir="$out" \
    "$here/generate.sbatch" "$spec" "$out" "$torsio")
merge=$(sbatch --parsable --dependency=afterok:"$gen" --chdir="$out" \
    "$here/merge.sbatch" "$out" "$n" "$torsio")
echo "generate: job $gen (array 1-$n); merge: job $merge -> $out/merged"
