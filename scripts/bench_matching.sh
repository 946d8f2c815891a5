#!/usr/bin/env bash
# Side-by-side matching benchmark of one pair list on one features-only
# COLMAP database: the stock COLMAP 3.8 CPU matcher (`colmap matches_importer
# --match_type pairs`, FLANN) against our vlad_hnsw_matcher's exact BLAS
# matcher, both verified by COLMAP. The pairs are our retrieval's (a
# retrieval-only run writes them; our full run retrieves the same ones).
# Prints time per pair, peak memory, how the verifications agree and, with
# IMAGES, the stock mapper's model on both databases.
#
# usage: scripts/bench_matching.sh DATABASE [IMAGES] [TRUTH_MODEL_TXT] [WORKDIR]
#   TRUTH_MODEL_TXT: true poses (tools/survey_simulator's truth/) for the
#   camera-centre RMS of both models.
# env: COLMAP_STOCK (default /usr/bin/colmap), COLMAP_OURS (default
#      build/colmap), EXTRA extra arguments for both (e.g.
#      "--SiftMatching.num_threads 2"), OURS_ARGS extra arguments of ours
#      (e.g. "--VladHnswMatching.use_priors off")
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
db=${1:?usage: bench_matching.sh DATABASE [IMAGES] [TRUTH_MODEL_TXT] [WORKDIR]}
images=${2:-}
truth=${3:-}
work=${4:-$(mktemp -d)}
stock=${COLMAP_STOCK:-/usr/bin/colmap}
ours=${COLMAP_OURS:-$root/build/colmap}
read -r -a extra <<<"${EXTRA:-}"
read -r -a ours_args <<<"${OURS_ARGS:-}"
metrics="python3 $root/tools/pair_metrics.py"
stats="python3 $root/tools/model_stats.py"
source "$root/tools/common.sh"
mkdir -p "$work"

require_features_only
div() { awk -v a="$1" -v b="$2" 'BEGIN { print a / b }'; }

echo "[bench] our retrieval (pairs only)" >&2
fresh_copy pairs
"$ours" vlad_hnsw_matcher --database_path "$work/pairs.db" "${ours_args[@]}" \
  --VladHnswMatching.retrieval_only 1 \
  --VladHnswMatching.match_list_path "$work/pairs.txt" >"$work/retrieval.log" 2>&1
num_pairs=$(wc -l <"$work/pairs.txt")

echo "[bench] stock matches_importer on $num_pairs pairs" >&2
fresh_copy stock
timed stock "$stock" matches_importer --database_path "$work/stock.db" \
  --match_list_path "$work/pairs.txt" --match_type pairs --SiftMatching.use_gpu 0 \
  "${extra[@]}"

echo "[bench] our vlad_hnsw_matcher (exact matching)" >&2
fresh_copy ours
# Without the expansion rounds (on by default since 2026-12-20), the pretest
# and the top-up (since 2026-12-22): the same pair list as stock's, the
# retrieved one.
timed ours "$ours" vlad_hnsw_matcher --database_path "$work/ours.db" "${ours_args[@]}" \
  --VladHnswMatching.expansion_rounds 0 --VladHnswMatching.pretest_retrieved 0 \
  --VladHnswMatching.topup_min_partners 0 \
  --VladHnswMatching.summary_path "$work/ours.json" "${extra[@]}"
$metrics matched "$work/ours.db" >"$work/ours.pairs"
$metrics matched "$work/stock.db" >"$work/stock.pairs"
if ! cmp -s "$work/ours.pairs" "$work/stock.pairs"; then
  echo "error: the two runs matched different pair lists" >&2
  exit 1
fi
ours_matching=$(python3 -c 'import json, sys
print(json.load(open(sys.argv[1]))["stages"][0]["seconds"])' "$work/ours.json")
stock_seconds=$(seconds stock)

echo
echo "Database: $db ($(sqlite3 "$db" 'SELECT COUNT(*) FROM images;') images," \
  "$(sqlite3 "$db" 'SELECT CAST(AVG(rows) AS INT) FROM descriptors;') features per image), $num_pairs pairs"
printf '| %-40s | %9s | %10s | %9s |\n' matcher "time (s)" "s per pair" "peak MiB"
printf '|%s|\n' "$(printf -- '-%.0s' {1..80})"
printf '| %-40s | %9s | %10.4f | %9s |\n' "stock matches_importer (FLANN)" "$stock_seconds" \
  "$(div "$stock_seconds" "$num_pairs")" "$(peak_mib stock)"
printf '| %-40s | %9.1f | %10.4f | %9s |\n' "ours, matching stage (exact)" "$ours_matching" \
  "$(div "$ours_matching" "$num_pairs")" "$(peak_mib ours)"
printf '| %-40s | %9s | %10s | %9s |\n' "ours, whole run (retrieval + matching)" "$(seconds ours)" - -
printf 'speed-up per pair (stock / our matching stage): %.2fx\n' \
  "$(div "$stock_seconds" "$ours_matching")"
read -r ref_ok ours_ok share mean median <<<"$($metrics agree "$work/stock.db" "$work/ours.db")"
echo "verified pairs (>= 15 inliers): stock $ref_ok, ours $ours_ok; share of stock's verified also verified by ours $share"
echo "inliers ours / stock over the pairs both verify: mean $mean, median $median"

[[ -n "$images" ]] || exit 0
printf '\n| %-14s | %10s | %8s | %6s | %8s | %16s |\n' "mapper on" registered points track "error px" "centre RMS truth"
printf '|%s|\n' "$(printf -- '-%.0s' {1..80})"
for run in stock ours; do
  echo "[bench] stock mapper on the $run database" >&2
  rm -rf "$work/map_$run"; mkdir -p "$work/map_$run"
  "$stock" mapper --database_path "$work/$run.db" --image_path "$images" \
    --output_path "$work/map_$run" >"$work/map_$run.log" 2>&1 || true
  m=$(largest_model "$stock" "$work/map_$run")
  [[ -n "$m" ]] || { echo "| $run | failed |"; continue; }
  "$stock" model_analyzer --path "$m" >"$work/map_$run.analyzer" 2>&1
  read -r reg pts track err <<<"$($stats analyzer "$work/map_$run.analyzer")"
  rms=-
  [[ -n "$truth" ]] && read -r rms _ <<<"$(center_rms "$stock" "$m" "$truth")"
  printf '| %-14s | %10s | %8s | %6s | %8s | %16s |\n' "$run" "$reg" "$pts" "$track" "$err" "$rms"
  "$stock" model_converter --input_path "$m" --output_path "$work/map_$run" \
    --output_type TXT >/dev/null 2>&1
done
# The two models' camera centres against each other (similarity-aligned): in
# metres when the stock model can first be aligned to the truth, else in
# the stock model's units.
if [[ -f "$work/map_stock/images.txt" && -f "$work/map_ours/images.txt" ]]; then
  reference=$work/map_stock units="stock model units"
  if [[ -n "$truth" ]]; then
    mkdir -p "$work/stock_in_truth"
    $stats centers "$truth/images.txt" >"$work/truth_centres.txt"
    if "$stock" model_aligner --input_path "$(largest_model "$stock" "$work/map_stock")" \
         --output_path "$work/stock_in_truth" --ref_images_path "$work/truth_centres.txt" \
         --ref_is_gps 0 --robust_alignment_max_error 5 >/dev/null 2>&1 &&
       "$stock" model_converter --input_path "$work/stock_in_truth" \
         --output_path "$work/stock_in_truth" --output_type TXT >/dev/null 2>&1; then
      reference=$work/stock_in_truth units=m
    fi
  fi
  read -r rms n <<<"$(center_rms "$stock" "$(largest_model "$stock" "$work/map_ours")" "$reference")"
  echo "camera centres, ours vs stock model (similarity-aligned): RMS $rms $units over $n images"
fi
