#!/bin/bash
# One task of the sweep's job array: its deterministic share of the runs (id % n == i).
# Submit from the repository root: sbatch scripts/slurm/sweep_array.sh
#SBATCH --job-name=hwb-sweep --array=0-15 --cpus-per-task=2 --time=00:30:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
SWEEP=${HWB_SWEEP:-scenarios/sweeps/paper_discharging_noisy.toml}
OUT=${HWB_SWEEP_OUT:-/scratch/$USER/sweeps}
./target/release/hwb sweep "$SWEEP" \
    --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" --jobs "${SLURM_CPUS_PER_TASK}" \
    --out "$OUT" --quiet
