#!/bin/bash
# One shard of a dpbench sweep per array task (deploy/slurm/README.md). Submit with submit.sh, which
# also queues the dependent merge job. Edit the #SBATCH lines for your cluster.
#SBATCH --job-name=dpbench-shard
#SBATCH --array=1-8
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
SCENARIO="${SCENARIO:-scenarios/robustness.toml}"
OUTROOT="${OUTROOT:-results/sweep}"
N="${SLURM_ARRAY_TASK_COUNT:-8}"
THREADS="${SLURM_CPUS_PER_TASK:-0}" deploy/sweep.sh shard "$SCENARIO" "$SLURM_ARRAY_TASK_ID" "$N" "$OUTROOT"
