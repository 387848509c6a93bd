#!/bin/bash
# The seed's μ ladders as a Slurm job array: task T runs `hyperstat sweep --test T` in
# OUT/test-TT (each ladder is sequential, each preset independent), resumed from its checkpoint
# when a task is requeued, with the same bits as one run.
#
#   sbatch --array=1-15 examples/slurm/sweeps.sbatch OUT [sweep options...]
#SBATCH --job-name=hyperstat-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=hyperstat-sweep-%A_%a.out
set -euo pipefail
out=$1
shift
t=${SLURM_ARRAY_TASK_ID:?run as a job array: sbatch --array=1-15}
exec "${HYPERSTAT:-hyperstat}" sweep --test "$t" --out "$out/test-$(printf %02d "$t")" --resume "$@"
