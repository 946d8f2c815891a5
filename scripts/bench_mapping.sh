#!/usr/bin/env bash
# Side-by-side mapping benchmark on one database with verified matches:
# stock COLMAP 3.8 mapper and hierarchical_mapper (same cluster size and
# overlap) against our parallel_mapper, with and without its final global BA.
#
# usage: scripts/bench_mapping.sh DATABASE IMAGES [TRUTH_MODEL_TXT] [WORKDIR]
#   TRUTH_MODEL_TXT: a text model of the true poses (e.g. the truth/ folder
#   that tools/survey_simulator writes) for the camera-centre RMS error after
#   a similarity alignment (colmap model_aligner). Without it the centres
#   are compared with mapper's model instead (model units).
# env: CLUSTER_SIZE (default 500), OVERLAP (default 50), COLMAP_STOCK,
#      COLMAP_OURS, SKIP_MAPPER=1 to leave out the (slow) plain mapper,
#      SKIP_NOBA=1 to leave out parallel_mapper without its final BA,
#      SKIP_HIERARCHICAL=1 to leave out hierarchical_mapper,
#      VARIANT_ARGS="--ParallelMapping.X Y ..." for one more parallel_mapper
#      run with these options (the row "parallel_variant"),
#      MAPPER_AGAIN=1 to run mapper a second time (its run-to-run spread:
#      the row "mapper_again", centres against the first run),
#      MAPPER_SEEDS="1 2 3" to run mapper again with each of these
#      --random_seed values (COLMAP's RANSAC draws; the default seed is 0):
#      mapper's spread over its random draws, rows "mapper_seedN",
#      OURS_SEEDS="1 2" the same for parallel_mapper (rows "parallel_seedN"),
#      MAPPER_INIT_PAIRS="12,13 30,31" to run mapper again from each of these
#      initial image pairs (--Mapper.init_image_id1/2; rows "mapper_initA_B"),
#      or MAPPER_INIT_PAIRS=N for the first N of init_pairs' candidates from
#      which mapper registers >= 90 % of its images: its spread over the one arbitrary choice
#      it makes, where it starts
# The last column sums the merges of parallel_mapper's summary.json: points
# of the merged-in models kept / fused with the same keypoints' point /
# dropped (conflicting tracks).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
db=${1:?usage: bench_mapping.sh DATABASE IMAGES [TRUTH_MODEL_TXT] [WORKDIR]}
images=${2:?usage}
truth=${3:-}
work=${4:-$(mktemp -d)}
stock=${COLMAP_STOCK:-/usr/bin/colmap}
ours=${COLMAP_OURS:-$root/build/colmap}
cluster_size=${CLUSTER_SIZE:-500}
overlap=${OVERLAP:-50}
stats="python3 $root/tools/model_stats.py"
source "$root/tools/common.sh"
mkdir -p "$work"

# run NAME COMMAND...: COMMAND timed (tools/common.sh) with a fresh output
# folder WORK/NAME; a failed run is a row of the table, not the end.
run() {
  rm -rf "${work:?}/$1"; mkdir -p "$work/$1"
  timed "$@" || true
}
# run_seeds PREFIX "SEEDS" COMMAND...: for each seed S, COMMAND with
# --random_seed S and its output in WORK/PREFIX<S> (the run "PREFIX<S>").
run_seeds() {
  local prefix=$1 seeds=$2 seed
  shift 2
  for seed in $seeds; do
    echo "[bench] $* --random_seed $seed" >&2
    run "$prefix$seed" "$@" --output_path "$work/$prefix$seed" --random_seed "$seed"
  done
}
# seed_runs PREFIX "SEEDS": the names of those runs.
seed_runs() { local seed; for seed in $2; do echo "$1$seed"; done; }
# init_pairs: candidate initial pairs "A,B" for mapper, best first: the
# verified pairs with the most inliers among those whose images are no
# earlier candidate's and no neighbour (image id +-1) of one; mapper's own
# pair (from its log) is not taken. A pair id is id1 * 2147483647 + id2
# (COLMAP's database.cc).
init_pairs() {
  local own
  own=$(grep -oP 'Initializing with image pair #\K[0-9]+ and #[0-9]+' "$work/mapper.log" 2>/dev/null |
        head -1 | sed 's/ and #/,/') || true
  sqlite3 "$db" "SELECT pair_id / 2147483647, pair_id % 2147483647 FROM two_view_geometries
                 WHERE config >= 2 ORDER BY rows DESC;" | python3 -c '
import sys
used = set(int(x) for x in sys.argv[1].split(",")) if sys.argv[1] else set()
for line in sys.stdin:
    a, b = (int(x) for x in line.split("|"))
    if {a - 1, a, a + 1, b - 1, b, b + 1} & used:
        continue
    print(f"{a},{b}")
    used |= {a, b}' "$own"
}
# registered DIR: the images of the largest model under DIR (0 if none).
registered() {
  local m
  m=$(largest_model "$stock" "$1")
  [[ -n "$m" ]] || { echo 0; return; }
  num_registered "$stock" "$m"
}
# init_runs "PAIRS": the names of the mapper runs from these initial pairs.
init_runs() { local p; for p in $1; do echo "mapper_init${p/,/_}"; done; }

[[ -z "${SKIP_MAPPER:-}" ]] && { echo "[bench] mapper" >&2; run mapper "$stock" mapper \
  --database_path "$db" --image_path "$images" --output_path "$work/mapper"; }
[[ -n "${MAPPER_AGAIN:-}" ]] && { echo "[bench] mapper again" >&2; run mapper_again "$stock" mapper \
  --database_path "$db" --image_path "$images" --output_path "$work/mapper_again"; }
run_seeds mapper_seed "${MAPPER_SEEDS:-}" "$stock" mapper --database_path "$db" \
  --image_path "$images"
# Mapper from other initial pairs: the ones given, or the first N
# candidates from which it reconstructs at least 90 % of the images that
# mapper registers (of the database's if mapper did not run): a pair it
# cannot start from (too narrow a baseline) or that stays a model of its
# own fails in seconds and is no row. One model each
# (COLMAP 3.8 starts every further model from the same given pair).
requested=${MAPPER_INIT_PAIRS:-} started=""
candidates=$requested
needed=$(registered "$work/mapper")
(( needed > 0 )) || needed=$(sqlite3 "$db" 'SELECT COUNT(*) FROM images;')
[[ "$requested" =~ ^[0-9]+$ ]] && candidates=$(init_pairs)
for pair in $candidates; do
  [[ "$requested" =~ ^[0-9]+$ ]] && (( $(wc -w <<<"$started") >= requested )) && break
  name=$(init_runs "$pair")
  echo "[bench] mapper from the initial pair ${pair/,/ and }" >&2
  run "$name" "$stock" mapper --database_path "$db" --image_path "$images" \
    --output_path "$work/$name" --Mapper.init_image_id1 "${pair%,*}" \
    --Mapper.init_image_id2 "${pair#*,}" --Mapper.multiple_models 0
  if (( $(registered "$work/$name") * 10 >= needed * 9 )); then
    started+=" $pair"
  else
    rm -rf "${work:?}/$name" "$work/$name.time" "$work/$name.log"
  fi
done
[[ -z "${SKIP_HIERARCHICAL:-}" ]] && { echo "[bench] hierarchical_mapper" >&2
run hierarchical "$stock" hierarchical_mapper --database_path "$db" \
  --image_path "$images" --output_path "$work/hierarchical" \
  --leaf_max_num_images "$cluster_size" --image_overlap "$overlap"; }
echo "[bench] parallel_mapper" >&2
# (Stock COLMAP rewrites the database header when it opens it; ours must not.)
before=$(sha256sum "$db" | cut -d' ' -f1)
run parallel "$ours" parallel_mapper --database_path "$db" --image_path "$images" \
  --output_path "$work/parallel" --ParallelMapping.max_cluster_size "$cluster_size" \
  --ParallelMapping.image_overlap "$overlap"
[[ -z "${SKIP_NOBA:-}" ]] && { echo "[bench] parallel_mapper without final BA" >&2
run parallel_noba "$ours" parallel_mapper --database_path "$db" --image_path "$images" \
  --output_path "$work/parallel_noba" --ParallelMapping.max_cluster_size "$cluster_size" \
  --ParallelMapping.image_overlap "$overlap" --ParallelMapping.global_ba 0; }
run_seeds parallel_seed "${OURS_SEEDS:-}" "$ours" parallel_mapper --database_path "$db" \
  --image_path "$images" --ParallelMapping.max_cluster_size "$cluster_size" \
  --ParallelMapping.image_overlap "$overlap"
[[ -n "${VARIANT_ARGS:-}" ]] && { echo "[bench] parallel_mapper $VARIANT_ARGS" >&2
# shellcheck disable=SC2086  # the options are words
run parallel_variant "$ours" parallel_mapper --database_path "$db" --image_path "$images" \
  --output_path "$work/parallel_variant" --ParallelMapping.max_cluster_size "$cluster_size" \
  --ParallelMapping.image_overlap "$overlap" $VARIANT_ARGS; }

# Without a truth: the centres against mapper's model.
reference=$truth
if [[ -z "$truth" && -f "$work/mapper.time" ]]; then
  m=$(largest_model "$stock" "$work/mapper")
  if [[ -n "$m" ]]; then
    mkdir -p "$work/mapper_reference"
    "$stock" model_converter --input_path "$m" --output_path "$work/mapper_reference" \
      --output_type TXT >/dev/null 2>&1 && reference=$work/mapper_reference
  fi
fi
merge_counts() {
  python3 -c 'import json, sys
d = json.load(open(sys.argv[1]))
m = [x for x in d["merges"] if x["success"]]
print("%d/%d/%d" % tuple(sum(x[k] for x in m) for k in
      ("points_kept", "points_fused", "points_dropped_conflicting")))' "$1" 2>/dev/null || echo -
}

echo
[[ -n "${VARIANT_ARGS:-}" ]] && echo "parallel_variant: $VARIANT_ARGS"
echo "Database: $db ($(sqlite3 "$db" 'SELECT COUNT(*) FROM images;') images), cluster size $cluster_size, overlap $overlap"
centre_label="centre RMS"
[[ -z "$truth" && -n "$reference" ]] && centre_label="vs mapper"
printf '| %-34s | %8s | %6s | %10s | %8s | %6s | %8s | %10s | %s |\n' method "time (s)" models registered points track "error px" "$centre_label" "merge kept/fused/dropped"
printf '|%s|\n' "$(printf -- '-%.0s' {1..140})"
# shellcheck disable=SC2046  # the run names are words
for run in mapper mapper_again $(seed_runs mapper_seed "${MAPPER_SEEDS:-}") \
    $(init_runs "$started") hierarchical \
    parallel $(seed_runs parallel_seed "${OURS_SEEDS:-}") parallel_noba parallel_variant; do
  [[ -f "$work/$run.time" ]] || continue
  m=$(largest_model "$stock" "$work/$run")
  nmodels=$(find "$work/$run" -maxdepth 2 -name cameras.bin | wc -l)
  if [[ -z "$m" ]]; then
    printf '| %-34s | %8s | %6s | %10s |\n' "$run" "$(cut -d' ' -f1 "$work/$run.time")" 0 "failed"
    continue
  fi
  "$stock" model_analyzer --path "$m" >"$work/$run.analyzer" 2>&1
  read -r reg pts track err <<<"$($stats analyzer "$work/$run.analyzer")"
  rms=-
  [[ -n "$reference" ]] && read -r rms _ <<<"$(center_rms "$stock" "$m" "$reference")"
  counts=-
  [[ -f "$work/$run/summary.json" ]] && counts=$(merge_counts "$work/$run/summary.json")
  printf '| %-34s | %8s | %6s | %10s | %8s | %6s | %8s | %10s | %s |\n' "$run" \
    "$(cut -d' ' -f1 "$work/$run.time")" "$nmodels" "$reg" "$pts" "$track" "$err" "$rms" "$counts"
done
[[ "$before" == "$(sha256sum "$db" | cut -d' ' -f1)" ]] || echo "WARNING: parallel_mapper changed the database" >&2
