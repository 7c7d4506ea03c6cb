#!/bin/bash
# Merges the array's shards into the unsharded sweep's runs.csv, summary and figures.
# Submit after the array: sbatch --dependency=afterok:<array job id> scripts/slurm/sweep_merge.sh
#SBATCH --job-name=hwb-merge --cpus-per-task=1 --time=00:10:00
#SBATCH --output=slurm-%j.out
set -euo pipefail
SWEEP=${HWB_SWEEP:-scenarios/sweeps/paper_discharging_noisy.toml}
OUT=${HWB_SWEEP_OUT:-/scratch/$USER/sweeps}
NAME=$(basename "$SWEEP" .toml)
./target/release/hwb sweep-merge "$SWEEP" "$OUT/$NAME"/shard_*_of_* --out "$OUT"
