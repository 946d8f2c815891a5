#!/usr/bin/env bash
# vlad_hnsw_matcher's presets for large surveys, through the colmap command,
# on generated feature databases (tools/synthetic_database: seconds to make,
# no rendering, with the true overlapping pairs):
#   - above VladHnswMatching.auto_max_raw_images the VLADs are projected by a
#     plain PCA and normalised again, and the pairs are as good as on the raw
#     VLADs (the preset before, a whitened PCA, lost most of the precision
#     here: 0.30 at this size);
#   - above auto_max_exact_images the index is HNSW;
#   - the GPS priors a generated database carries gate the pairs.
# Needs SYNTHETIC_DATABASE (the built tools/synthetic_database) too.
source "$(dirname "$0")/lib.sh"
: "${SYNTHETIC_DATABASE:?set SYNTHETIC_DATABASE to the built synthetic_database}"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
metrics="python3 $(dirname "$0")/../tools/pair_metrics.py"

logged "$work/gen.log" "$SYNTHETIC_DATABASE" --database_path "$work/plain.db" \
  --truth_pairs "$work/plain.truth" --num_images 400 --num_features 1000
logged "$work/gen_gps.log" "$SYNTHETIC_DATABASE" --database_path "$work/gps.db" \
  --truth_pairs "$work/gps.truth" --num_images 400 --num_features 1000 --position_noise 5

# retrieve NAME DB OPTIONS...: retrieval only, its pairs in NAME.pairs, its
# summary in NAME.json, its log in NAME.log.
retrieve() {
  local name=$1 db=$2
  shift 2
  logged "$work/$name.log" "$COLMAP" vlad_hnsw_matcher --database_path "$db" \
    --VladHnswMatching.retrieval_only 1 --VladHnswMatching.match_list_path "$work/$name.pairs" \
    --VladHnswMatching.summary_path "$work/$name.json" "$@"
}
# score NAME TRUTH: "pairs precision recall" of NAME's pairs.
score() { $metrics score "$work/$1.pairs" "$2"; }
at_least() { python3 -c "import sys; sys.exit(0 if float('$1') >= float('$2') else 1)"; }
descriptors() {
  echo "$(json_value "$work/$1.json" 'd["retrieval"]["pca"]')" \
    "$(json_value "$work/$1.json" 'd["retrieval"]["descriptor_dimension"]')" \
    "$(json_value "$work/$1.json" 'd["retrieval"]["index"]')"
}

# 400 images: raw VLADs, exact search.
retrieve raw "$work/plain.db"
check "400 images: raw 32,768-D VLADs, exact search ($(descriptors raw))" \
  test "$(descriptors raw)" = "false 32768 exact"
read -r _ raw_p raw_r <<<"$(score raw "$work/plain.truth")"
check "raw VLADs: precision $raw_p >= 0.95, recall $raw_r >= 0.9" \
  bash -c "$(declare -f at_least); at_least $raw_p 0.95 && at_least $raw_r 0.9"

# The large-survey preset, forced at this size: a plain PCA (capped at the
# 400 training VLADs' rank), exact search.
retrieve pca "$work/plain.db" --VladHnswMatching.auto_max_raw_images 100
check "above auto_max_raw_images: PCA to 399 dimensions, exact search ($(descriptors pca))" \
  test "$(descriptors pca)" = "true 399 exact"
check "the log names the descriptors and the index" \
  grep -q "Global descriptors: PCA of the 32768-D VLADs to 399 dimensions, exact search" "$work/pca.log"
read -r _ pca_p pca_r <<<"$(score pca "$work/plain.truth")"
check "PCA: precision $pca_p and recall $pca_r within 0.03 of the raw VLADs' ($raw_p, $raw_r)" \
  python3 -c "import sys; sys.exit(0 if abs($pca_p - $raw_p) <= 0.03 and abs($pca_r - $raw_r) <= 0.03 else 1)"

retrieve hnsw "$work/plain.db" --VladHnswMatching.auto_max_raw_images 100 \
  --VladHnswMatching.auto_max_exact_images 100
check "above auto_max_exact_images: HNSW ($(descriptors hnsw))" \
  test "$(descriptors hnsw)" = "true 399 hnsw"
read -r _ hnsw_p hnsw_r <<<"$(score hnsw "$work/plain.truth")"
check "HNSW on the PCA: precision $hnsw_p >= 0.95, recall $hnsw_r >= 0.9" \
  bash -c "$(declare -f at_least); at_least $hnsw_p 0.95 && at_least $hnsw_r 0.9"

# GPS priors (5 m noise) written by the generator gate the pairs.
retrieve gps "$work/gps.db" --VladHnswMatching.auto_max_raw_images 100
check "every image's GPS prior is used ($(json_value "$work/gps.json" 'd["retrieval"]["priors"]["usable"]') of 400, gated $(json_value "$work/gps.json" 'd["retrieval"]["priors"]["gated"]'))" \
  test "$(json_value "$work/gps.json" 'd["retrieval"]["priors"]["usable"]') $(json_value "$work/gps.json" 'd["retrieval"]["priors"]["gated"]')" = "400 true"
read -r _ gps_p _ <<<"$(score gps "$work/gps.truth")"
check "gated by the priors: precision $gps_p >= 0.99" at_least "$gps_p" 0.99

echo "$num_passed passed, $num_failed failed"
[[ $num_failed -eq 0 ]]
