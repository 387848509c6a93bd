#!/bin/bash
# Submit the frames of a trajectory as a job array of N tasks and the merge job after it.
#
#   bash examples/slurm/submit-frames.sh [--wait] DUMP SPEC N OUT [analyze options...]
#
# prints the two job ids; with --wait, returns when the merge job has ended, with its exit
# code. The series of one run is then OUT/series.csv. Run from the folder the tasks should
# write their logs in; DUMP and OUT must be on a file system every node sees.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
wait=()
if [ "${1:-}" = --wait ]; then wait=(--wait); shift; fi
dump=$1 spec=$2 n=$3 out=$4
shift 4
array=$(sbatch --parsable --array=0-$((n - 1)) "$here/frames.sbatch" "$dump" "$spec" "$out" "$@")
echo "array job $array ($n tasks)"
merge=$(sbatch --parsable "${wait[@]}" --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
  "$here/frames-merge.sbatch" "$dump" "$spec" "$out" "$n" "$@")
echo "merge job $merge -> $out/series.csv"
if [ ${#wait[@]} -gt 0 ]; then
  # sbatch --wait returns 0 for a job cancelled before it ran (a failed array task): ask.
  state=$(scontrol show job "$merge" -o | grep -o 'JobState=[A-Z_]*' || echo "JobState=unknown")
  if [ "$state" != JobState=COMPLETED ]; then
    echo "merge job $merge: ${state#JobState=} (an array task failed: see hyperstat-frames-${array}_*.out)" >&2
    exit 1
  fi
fi
