#!/bin/bash
# The merge step of frames.sbatch: the N shard series in OUT into OUT/series.csv, checked
# against their manifests (a missing, unfinished or foreign shard is a one-line error naming
# its file, exit 2). The options must be those of the array tasks.
#
#   sbatch --dependency=afterok:ARRAY_JOB examples/slurm/frames-merge.sbatch DUMP SPEC OUT N [analyze options...]
#SBATCH --job-name=hyperstat-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=hyperstat-merge-%j.out
set -euo pipefail
dump=$1 spec=$2 out=$3 n=$4
shift 4
shards=()
for ((i = 0; i < n; i++)); do shards+=("$out/shard-$i.csv"); done
exec "${HYPERSTAT:-hyperstat}" analyze "$dump" --frames "$spec" --series "$out/series.csv" \
  --merge "${shards[@]}" "$@"
