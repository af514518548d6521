#!/bin/bash
# The merge of a dpbench sweep, queued by submit.sh to start after every shard succeeded.
#SBATCH --job-name=dpbench-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:20:00
#SBATCH --output=slurm-merge-%j.out
set -euo pipefail
SCENARIO="${SCENARIO:-scenarios/robustness.toml}"
OUTROOT="${OUTROOT:-results/sweep}"
N="${N:-8}"
deploy/sweep.sh merge "$SCENARIO" "$N" "$OUTROOT" "${OUT:-$OUTROOT/merged}"
