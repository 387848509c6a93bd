#!/bin/bash
# One task of a Slurm job array over the frames of a LAMMPS trajectory: task I of N analyses
# shard I/N of the chosen frames (those whose place among them is I modulo N, each read by
# seeking) into OUT/shard-I.csv and its manifest OUT/shard-I.csv.shard.json. A task that is
# requeued continues after its last row (--resume). submit-frames.sh submits the array and the
# merge job (frames-merge.sbatch), which runs once every task has succeeded.
#
#   sbatch --array=0-3 examples/slurm/frames.sbatch DUMP SPEC OUT [analyze options...]
#
# HYPERSTAT names the binary (default: hyperstat on the PATH).
#SBATCH --job-name=hyperstat-frames
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=hyperstat-frames-%A_%a.out
set -euo pipefail
dump=$1 spec=$2 out=$3
shift 3
# The array must be --array=0-(N-1): the task count is then the shard count.
i=${SLURM_ARRAY_TASK_ID:?run as a job array: sbatch --array=0-N-1}
n=${SLURM_ARRAY_TASK_COUNT:?run as a job array: sbatch --array=0-N-1}
mkdir -p "$out"
exec "${HYPERSTAT:-hyperstat}" analyze "$dump" --frames "$spec" --shard "$i/$n" \
  --series "$out/shard-$i.csv" --resume --quiet "$@"
