#!/usr/bin/env bash
# vlad_hnsw_matcher's presets for large surveys, through the colmap command,
# on generated feature databases (tools/synthetic_database: seconds to make,
# no rendering, with the true overlapping pairs):
#   - with a PCA (pca_dim > 0; the preset above 2,000 images) the VLADs are
#     projected by a plain PCA and normalised again, and the pairs are as
#     good as on the raw VLADs (the preset before, a whitened PCA, lost most
#     of the precision here: 0.30 at this size);
#   - with index_type hnsw (the preset above 100,000 images) as good again;
#   (the presets' switch by survey size: pair_retriever_test.cc)
#   - the GPS priors a generated database carries lose none of the pairs
#     VLAD alone finds.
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
# summary in NAME.json, its log in NAME.log. The first run trains the
# codebook and writes it; the others read it (both databases hold the same
# features), which keeps the test short.
retrieve() {
  local name=$1 db=$2
  shift 2
  logged "$work/$name.log" "$COLMAP" vlad_hnsw_matcher --database_path "$db" \
    --VladHnswMatching.retrieval_only 1 --VladHnswMatching.match_list_path "$work/$name.pairs" \
    --VladHnswMatching.summary_path "$work/$name.json" \
    --VladHnswMatching.codebook_path "$work/codebook.bin" "$@"
}
# score NAME TRUTH: "pairs precision recall" of NAME's pairs.
score() { $metrics score "$work/$1.pairs" "$2"; }
# expect NAME WHAT DESCRIPTORS: NAME used DESCRIPTORS ("pca dimension index"
# of its summary), and its pairs of the plain database have precision >= 0.95
# and recall >= 0.9; leaves them in precision and recall.
expect() {
  local used
  used="$(json_value "$work/$1.json" 'd["retrieval"]["pca"]') $(json_value "$work/$1.json" \
    'd["retrieval"]["descriptor_dimension"]') $(json_value "$work/$1.json" 'd["retrieval"]["index"]')"
  check "$2: $3 (pca, dimensions, index: $used)" test "$used" = "$3"
  read -r _ precision recall <<<"$(score "$1" "$work/plain.truth")"
  check "$2: precision $precision >= 0.95, recall $recall >= 0.9" \
    python3 -c "import sys; sys.exit(0 if $precision >= 0.95 and $recall >= 0.9 else 1)"
}

# 400 images: raw VLADs, exact search.
retrieve raw "$work/plain.db"
expect raw "400 images" "false 32768 exact"
raw_p=$precision raw_r=$recall

# The large-survey preset, asked for at this size: a plain PCA (capped at the
# 400 training VLADs' rank), exact search, as good as the raw VLADs.
retrieve pca "$work/plain.db" --VladHnswMatching.pca_dim 1024
expect pca "pca_dim 1024" "true 399 exact"
check "the log names the descriptors and the index" \
  grep -q "Global descriptors: PCA of the 32768-D VLADs to 399 dimensions, exact search" "$work/pca.log"
check "PCA: precision $precision and recall $recall within 0.03 of the raw VLADs' ($raw_p, $raw_r)" \
  python3 -c "import sys; sys.exit(0 if abs($precision - $raw_p) <= 0.03 and abs($recall - $raw_r) <= 0.03 else 1)"

retrieve hnsw "$work/plain.db" --VladHnswMatching.pca_dim 1024 \
  --VladHnswMatching.index_type hnsw
expect hnsw "index_type hnsw" "true 399 hnsw"

# GPS priors (5 m noise) written by the generator gate the pairs.
retrieve gps "$work/gps.db" --VladHnswMatching.pca_dim 1024
check "every image's GPS prior is used ($(json_value "$work/gps.json" 'd["retrieval"]["priors"]["usable"]') of 400, gated $(json_value "$work/gps.json" 'd["retrieval"]["priors"]["gated"]'))" \
  test "$(json_value "$work/gps.json" 'd["retrieval"]["priors"]["usable"]') $(json_value "$work/gps.json" 'd["retrieval"]["priors"]["gated"]')" = "400 true"
read -r gps_n gps_p gps_r <<<"$(score gps "$work/gps.truth")"
check "with the priors: precision $gps_p >= 0.95, recall $gps_r >= 0.9 ($gps_n pairs)" \
  python3 -c "import sys; sys.exit(0 if $gps_p >= 0.95 and $gps_r >= 0.9 else 1)"
# The priors only veto pairs that cannot overlap and add near ones: none of
# the VLAD-alone pairs that overlap is lost.
python3 - "$work/pca.pairs" "$work/gps.pairs" "$work/gps.truth" <<'PY' >"$work/lost.txt"
import sys
read = lambda p: {tuple(sorted(l.split()[:2])) for l in open(p) if l.strip()}
alone, gated, truth = (read(p) for p in sys.argv[1:4])
print(len((alone & truth) - gated))
PY
check "... and it keeps every overlapping pair VLAD alone keeps (lost: $(cat "$work/lost.txt"))" \
  test "$(cat "$work/lost.txt")" -eq 0

finish
