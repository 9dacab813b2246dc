#!/usr/bin/env bash
# Example Slurm job array running one sweep in N shards, one shard per array task,
# then merging them. Submit from the repository root:
#
#   sbatch --array=1-8 tools/slurm_sweep.sh scenarios/sweeps/sec6b_start_grid.yaml out/grid
#   # when all tasks are done (or chain it with --dependency=afterok:<jobid>):
#   build/apps/safeqp merge out/grid.shard*-of-8.h5 -o out/grid.h5 --csv out/grid.csv
#
# Each task writes out/grid.shard<K>-of-<N>.h5. A task that is killed or preempted
# resumes where it stopped when it is run again (--requeue is safe): finished runs are
# kept in <file>.journal and a finished shard is never recomputed.
#SBATCH --job-name=safeqp-sweep
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --requeue
set -euo pipefail
sweep=${1:?usage: slurm_sweep.sh SWEEP.yaml OUT_PREFIX}
prefix=${2:?usage: slurm_sweep.sh SWEEP.yaml OUT_PREFIX}
k=${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=1-N)}
n=${SLURM_ARRAY_TASK_COUNT:?run as a job array (sbatch --array=1-N)}
mkdir -p "$(dirname "$prefix")"
exec "${SAFEQP:-build/apps/safeqp}" sweep "$sweep" --shard "$k/$n" -j "${SLURM_CPUS_PER_TASK:-2}" \
  -o "$prefix.shard$k-of-$n.h5" --quiet
