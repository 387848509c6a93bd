#!/bin/bash
# One jamming ladder per seed as a Slurm job array (the jamming literature's several seeds per
# point): task S runs `hyperstat jam-sweep --seed S` in OUT/seed-SSS (each ladder sequential,
# each seed independent), resumed from its checkpoint when a task is requeued, with the same
# bits as one run.
#
#   sbatch --array=1-5 examples/slurm/jam-seeds.sbatch OUT --grains 1681 --pressure 1 [jam-sweep options...]
#SBATCH --job-name=hyperstat-jam
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=hyperstat-jam-%A_%a.out
set -euo pipefail
out=$1
shift
s=${SLURM_ARRAY_TASK_ID:?run as a job array: sbatch --array=1-5}
exec "${HYPERSTAT:-hyperstat}" jam-sweep --seed "$s" --out "$out/seed-$(printf %03d "$s")" --resume "$@"
