#!/usr/bin/env bash
# Mapping across the survey matrix (issue 42): on each row of
# scripts/bench_pair_matrix.sh (every pair matched and verified: the dense
# case), stock COLMAP 3.8 mapper against our parallel_mapper, from one run,
# in one table. Methods (METHODS, in this order):
#   mapper         stock mapper, its defaults
#   mapper_light   stock mapper with the BA schedule of our clusters
#                  (ParallelMapping.cluster_ba_schedule light): what a user
#                  gets from mapper by setting four Mapper.* options
#   ours           parallel_mapper, its defaults
#   ours_colmap    parallel_mapper with cluster_ba_schedule colmap (the
#                  clusters' mappers as stock mapper)
#   ours_split     parallel_mapper with clusters of SPLIT_SIZE images
#                  (default 20) and SPLIT_OVERLAP (5): merges on every row
# Columns: wall seconds, registered images, points, mean track length,
# mean reprojection error (px), camera centres RMS after a similarity to
# the generated truth (m; real rows: to mapper's model, model units).
#
# usage: scripts/bench_mapping_matrix.sh [WORKDIR]
# env: ROWS (default "nadir dense sparse corridor orbit relief two_heights
#      oblique_rig nadir_120 real:brighton_beach real:copr"), METHODS,
#      SPLIT_SIZE, SPLIT_OVERLAP, COLMAP_STOCK, COLMAP_OURS, CACHE (as
#      bench_pair_matrix.sh)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
stock=${COLMAP_STOCK:-/usr/bin/colmap}
ours=${COLMAP_OURS:-$root/build/colmap}
rows=${ROWS:-nadir dense sparse corridor orbit relief two_heights oblique_rig nadir_120 real:brighton_beach real:copr}
methods=${METHODS:-mapper mapper_light ours ours_colmap ours_split}
split_size=${SPLIT_SIZE:-20}
split_overlap=${SPLIT_OVERLAP:-5}
stats="python3 $root/tools/model_stats.py"
source "$root/tools/common.sh"
mkdir -p "$work"
# The light schedule's Mapper.* values (parallel_sfm/cluster_mapper.cc).
light=(--Mapper.ba_global_images_ratio 3 --Mapper.ba_global_points_ratio 3
       --Mapper.ba_local_max_refinements 1 --Mapper.ba_global_max_refinements 1
       --Mapper.ba_local_function_tolerance 1e-3)

# map_row METHOD DB IMAGES OUT: one method's run into OUT, timed as
# WORK/METHOD (tools/common.sh).
map_row() {
  local method=$1 db=$2 images=$3 out=$4
  rm -rf "$out"; mkdir -p "$out"
  case $method in
    mapper) timed "$method" "$stock" mapper --database_path "$db" --image_path "$images" \
              --output_path "$out" ;;
    mapper_light) timed "$method" "$stock" mapper --database_path "$db" --image_path "$images" \
              --output_path "$out" "${light[@]}" ;;
    ours) timed "$method" "$ours" parallel_mapper --database_path "$db" --image_path "$images" \
              --output_path "$out" --ParallelMapping.write_report 0 ;;
    ours_colmap) timed "$method" "$ours" parallel_mapper --database_path "$db" \
              --image_path "$images" --output_path "$out" --ParallelMapping.write_report 0 \
              --ParallelMapping.cluster_ba_schedule colmap ;;
    ours_split) timed "$method" "$ours" parallel_mapper --database_path "$db" \
              --image_path "$images" --output_path "$out" --ParallelMapping.write_report 0 \
              --ParallelMapping.max_cluster_size "$split_size" \
              --ParallelMapping.image_overlap "$split_overlap" ;;
    *) echo "unknown method $method" >&2; return 1 ;;
  esac
}

table=$work/mapping_matrix.md
{
  echo "| survey | images | method | time (s) | vs mapper | registered | points | track | error (px) | centres |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
} >"$table"
# shellcheck disable=SC2086  # the rows are words
PREPARE_ONLY=1 ROWS="$rows" "$root/scripts/bench_pair_matrix.sh" "$work/prepare" >"$work/rows.txt"
while read -r name dir _; do
  [[ " $rows " == *" $name "* ]] || continue
  echo "[mapping matrix] $name" >&2
  images=$dir/images
  truth=
  [[ -d "$dir/survey/truth" ]] && truth=$dir/survey/truth
  num_images=$(sqlite3 "$dir/exhaustive.db" 'SELECT COUNT(*) FROM images;')
  mapper_seconds= reference=
  for method in $methods; do
    # A fresh copy each: stock COLMAP rewrites the database header.
    cp "$dir/exhaustive.db" "$work/row.db"
    rm -f "$work/row.db-wal" "$work/row.db-shm"
    out=$work/$name/$method
    map_row "$method" "$work/row.db" "$images" "$out" || true
    model=$(largest_model "$stock" "$out")
    seconds=$(seconds "$method")
    if [[ -z "$model" ]]; then
      echo "| $name | $num_images | $method | $seconds | | failed | | | | |" >>"$table"
      continue
    fi
    [[ $method == mapper ]] && mapper_seconds=$seconds
    if [[ -z "$truth" && -z "$reference" && $method == mapper ]]; then
      reference=$work/$name/mapper_txt; mkdir -p "$reference"
      "$stock" model_converter --input_path "$model" --output_path "$reference" \
        --output_type TXT >/dev/null 2>&1
    fi
    "$stock" model_analyzer --path "$model" >"$work/$method.analyzer" 2>&1
    read -r reg pts track err <<<"$($stats analyzer "$work/$method.analyzer")"
    centres=-
    if [[ -n "${truth:-$reference}" ]]; then
      read -r centres _ <<<"$(center_rms "$stock" "$model" "${truth:-$reference}")"
    fi
    ratio=-
    [[ -n "$mapper_seconds" ]] && ratio=$(python3 -c "print(f'{$seconds / $mapper_seconds:.2f}x')")
    printf '| %s | %s | %s | %s | %s | %s | %s | %.3f | %.4f | %s |\n' "$name" "$num_images" \
      "$method" "$seconds" "$ratio" "$reg" "$pts" "$track" "$err" "$centres" >>"$table"
  done
done <"$work/rows.txt"
echo
echo "Centres: RMS after a similarity to the generated truth (m); real rows: to mapper's model (its units)."
cat "$table"
