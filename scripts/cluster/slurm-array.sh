#!/usr/bin/env bash
# Runs a suite as a Slurm job array, one shard per task, then merges the
# shard databases into one.
#
#   scripts/cluster/slurm-array.sh SUITE.yaml SHARDS [OUT.db] [-- sbatch args...]
#
# Submits two jobs: an array of SHARDS tasks, task K running
#   trajbench run SUITE --shard K/SHARDS --db OUT.shards/shard-K.db --resume
# (--resume: a requeued task continues where it stopped), and, after every
# task ended (afterany: a failed shard still leaves its finished runs), one
# job that runs `trajbench merge OUT.db OUT.shards/shard-*.db`. Sharding is
# deterministic (by run key), so shards never overlap and the merged
# database equals an unsharded run in its run keys.
#
# Environment: TRAJBENCH (default: build/bin/trajbench next to this script's
# tree), JOBS per task (default: the task's SLURM_CPUS_PER_TASK, else 1).
set -euo pipefail
if [ $# -lt 2 ]; then
  sed -n '2,17p' "$0"
  exit 2
fi
suite=$(realpath "$1")
shards=$2
out=$(realpath -m "${3:-$(basename "${suite%.*}").db}")
shift $(($# >= 3 ? 3 : 2))
[ "${1:-}" = "--" ] && shift
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=$(realpath "${TRAJBENCH:-$root/build/bin/trajbench}")
dir="${out%.db}.shards"
mkdir -p "$dir"

array=$(sbatch --parsable --array=1-"$shards" --job-name=trajbench-shard \
  --output="$dir/shard-%a.log" "$@" --wrap \
  "\"$bin\" run \"$suite\" --shard \${SLURM_ARRAY_TASK_ID}/$shards \
   --db \"$dir/shard-\${SLURM_ARRAY_TASK_ID}.db\" --resume \
   --jobs \${JOBS:-\${SLURM_CPUS_PER_TASK:-1}}")
merge=$(sbatch --parsable --dependency=afterany:"$array" --job-name=trajbench-merge \
  --output="$dir/merge.log" --wrap \
  "rm -f \"$out\" && \"$bin\" merge \"$out\" \"$dir\"/shard-*.db")
echo "submitted array job $array ($shards shards into $dir) and merge job $merge -> $out"
