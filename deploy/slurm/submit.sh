#!/bin/bash
# Submit the shard array and the merge job that waits for all of it: deploy/slurm/submit.sh [N]
set -euo pipefail
N="${1:-8}"
export SCENARIO="${SCENARIO:-scenarios/robustness.toml}" OUTROOT="${OUTROOT:-results/sweep}" N
array=$(sbatch --parsable --array="1-$N" deploy/slurm/sweep.sbatch)
sbatch --dependency="afterok:$array" deploy/slurm/merge.sbatch
