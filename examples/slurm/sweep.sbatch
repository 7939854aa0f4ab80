#!/usr/bin/env bash
# A Slurm job array that runs one experiment as N deterministic shards, one per array task,
# then merges them. Every shard runs the same episodes-modulo-N slice whatever node it lands
# on, so the merged run is byte-identical to an unsharded run (same config, same seeds).
#
#   sbatch --array=0-7 examples/slurm/sweep.sbatch configs/paper_slow_retention.toml
#   # when all tasks are done (or as a dependent job):
#   sbatch --dependency=afterok:<jobid> --wrap \
#     "target/release/vlnbound merge runs/paper_slow_retention/shard-*-of-8 --out runs/paper_slow_retention"
#
# A preempted or failed task is simply resubmitted: `--resume` keeps what it finished.
#SBATCH --job-name=vlnbound-sweep
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=02:00:00
#SBATCH --output=logs/%x-%A_%a.out
set -euo pipefail
config="${1:?usage: sbatch --array=0-(N-1) examples/slurm/sweep.sbatch CONFIG}"
n="${SLURM_ARRAY_TASK_COUNT:?run as a job array}"
i="${SLURM_ARRAY_TASK_ID:?run as a job array}"
# Built once on the login node: cargo build --release --workspace
exe="${VLNBOUND_EXE:-target/release/vlnbound}"
# Real data: export VLNBOUND_DATA=/path/to/data before sbatch (it is inherited).
"$exe" run "$config" --shard "$i/$n" --resume --workers "${SLURM_CPUS_PER_TASK:-0}" --quiet
