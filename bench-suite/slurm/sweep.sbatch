#!/bin/bash
# Run a bench-suite sweep as a Slurm job array: task i of n runs every n-th job
# (`--shard i/n`) into a folder of its own; a last step merges the shards.
#
#   sbatch --array=0-9 bench-suite/slurm/sweep.sbatch best      # 10 shards of `best`
#   # when all tasks are done:
#   bench-suite merge results/best-shard-*/ --out results/best-merged
#
# Each task uses the CPUs Slurm gives it (rayon follows --threads).
#SBATCH --job-name=pathsearch
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
AGENT=${1:-best}
SEEDS=${SEEDS:-0..20}  # 20 seeds, 0 to 19, as the report
N=${SLURM_ARRAY_TASK_COUNT:?run with sbatch --array=0-K}
I=${SLURM_ARRAY_TASK_ID:?run with sbatch --array=0-K}
cargo build --release -q -p bench-suite
./target/release/bench-suite run --agent "$AGENT" --seeds "$SEEDS" \
  --shard "$I/$N" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --out "results/$AGENT-shard-$I"
