#!/usr/bin/env bash
# parallel_mapper on a Slurm cluster without MPI: the partition here (it
# takes seconds), then one array task per cluster, then the merge once all
# tasks have succeeded. Every job works on the same workspace, which must be
# on a file system that all nodes share, as must the database (read only)
# and the images. A failed or killed task is simply submitted again (or the
# merge maps any cluster no task stored). Uses the default workspace,
# OUTPUT/workspace. Cannot be run on a machine without
# Slurm; the stage commands it calls are what tests/e2e_parallel_mapper.sh
# runs one after another.
#
# usage: scripts/slurm_parallel_mapper.sh DB IMAGES OUTPUT [OPTIONS...]
# env:   COLMAP (default build/colmap), SBATCH_OPTIONS (e.g. "-p long -c 8")
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
colmap=${COLMAP:-$root/build/colmap}
db=${1:?usage: slurm_parallel_mapper.sh DB IMAGES OUTPUT [OPTIONS...]}
images=${2:?}
output=${3:?}
shift 3
args=(--database_path "$db" --image_path "$images" --output_path "$output" "$@")

"$colmap" parallel_mapper "${args[@]}" --ParallelMapping.stage partition
n=$(grep -c '^cluster ' "$output/workspace/partition.txt")
# shellcheck disable=SC2086
array=$(sbatch --parsable ${SBATCH_OPTIONS:-} --array="0-$((n - 1))" \
  --job-name=pm_cluster --wrap "'$colmap' parallel_mapper $(printf '%q ' "${args[@]}") \
  --ParallelMapping.stage cluster --ParallelMapping.cluster_index \$SLURM_ARRAY_TASK_ID")
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_OPTIONS:-} --dependency="afterok:$array" \
  --job-name=pm_merge --wrap "'$colmap' parallel_mapper $(printf '%q ' "${args[@]}") \
  --ParallelMapping.stage merge")
echo "submitted: $n cluster tasks (job $array), merge (job $merge)"
