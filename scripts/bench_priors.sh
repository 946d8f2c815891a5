#!/usr/bin/env bash
# Pairs from priors (issue 13), every method on the same features: which
# pairs each chooses, scored against exhaustive matching, and what COLMAP's
# mapper makes of them.
#   precision  share of the chosen pairs with >= 15 verified inliers under
#              exhaustive matching (wasted matching time);
#   recall@K   share of the union of each image's K partners with the most
#              exhaustive inliers that were chosen (K = 5, 10).
# The mapper runs on the exhaustive database cut down to each method's pairs
# (the matches of a pair do not depend on the other pairs), so that the
# reconstructions differ by the pairs alone.
#
# usage: scripts/bench_priors.sh FEATURES_DB EXHAUSTIVE_DB IMAGE_PATH [TRUTH_DIR] [WORKDIR]
#   FEATURES_DB    features only; EXHAUSTIVE_DB: the same after exhaustive_matcher
#   TRUTH_DIR      a text model of the true cameras (survey_simulator's truth/)
# env: COLMAP_STOCK (/usr/bin/colmap), COLMAP_OURS (build/colmap), TOP_K (30),
#      VOCAB_WORDS (65536), VARIANT_ARGS (our whole matcher with these options
#      as one more row, "ours_variant"), MAPPER (list of methods to map,
#      default "exhaustive ours_priors ours_paper spatial vocab", and
#      ours_variant with VARIANT_ARGS), FULL (0): 1 also
#      runs the full matchers (ours, vocab_tree_matcher, spatial_matcher) for
#      their times; with 0, spatial_matcher's pairs are its rule applied to
#      the priors (the 50 nearest within 100 m, ignore_z, as COLMAP 3.8's
#      defaults), since its matching of up to 50 pairs per image is what
#      makes it slow on a small survey.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
features=${1:?usage: bench_priors.sh FEATURES_DB EXHAUSTIVE_DB IMAGE_PATH [TRUTH_DIR] [WORKDIR]}
exhaustive=${2:?}
images=${3:?}
truth=${4:-}
work=${5:-$(mktemp -d)}
stock=${COLMAP_STOCK:-/usr/bin/colmap}
ours=${COLMAP_OURS:-$root/build/colmap}
top_k=${TOP_K:-30}
vocab_words=${VOCAB_WORDS:-65536}
to_map=${MAPPER-exhaustive ours_priors ours_paper spatial vocab${VARIANT_ARGS:+ ours_variant}}
metrics="python3 $root/tools/pair_metrics.py"
source "$root/tools/common.sh"
mkdir -p "$work"

db=$features  # what the helpers of tools/common.sh copy (fresh_copy)
# retrieve NAME OPTIONS...: our pairs, retrieval only (no expansion: it
# needs matching), on a copy of the exhaustive database.
retrieve() { ours_retrieval "$1" "$exhaustive" "${@:2}"; }
# run_full NAME OPTIONS...: our whole matcher on a copy of the features
# (retrieval, matching, the expansion rounds); its pairs are every pair it
# matched.
run_full() { ours_matcher "$1" "$features" "${@:2}"; }

echo "[bench] ours" >&2
run_full ours_priors --VladHnswMatching.use_priors on
retrieve ours_paper --VladHnswMatching.use_priors off
# shellcheck disable=SC2086  # the options are words
[[ -n "${VARIANT_ARGS:-}" ]] && run_full ours_variant $VARIANT_ARGS
# OpenSfM-like: the VLAD top 20, less the pairs the GPS vetoes.
retrieve gps_vlad_top20 --VladHnswMatching.use_priors on --VladHnswMatching.selection fixed \
  --VladHnswMatching.fixed_num_neighbors 20
full=${FULL:-0}
if [[ $full == 1 ]]; then
  echo "[bench] spatial_matcher (COLMAP defaults)" >&2
  fresh_copy spatial
  timed spatial "$stock" spatial_matcher --database_path "$work/spatial.db" --SiftMatching.use_gpu 0
  $metrics matched "$work/spatial.db" >"$work/spatial.pairs"
else
  $metrics spatial "$features" >"$work/spatial.pairs"
fi
echo "[bench] vocab tree (top $top_k)" >&2
fresh_copy vocab
timed vocab_builder "$stock" vocab_tree_builder --database_path "$work/vocab.db" \
  --vocab_tree_path "$work/tree.bin" --num_visual_words "$vocab_words"
timed vocab_retriever "$stock" vocab_tree_retriever --database_path "$work/vocab.db" \
  --vocab_tree_path "$work/tree.bin" --num_images $((top_k + 1))
$metrics retriever "$work/vocab_retriever.log" "$top_k" >"$work/vocab.pairs"
[[ $full == 1 ]] && timed vocab_matcher "$stock" vocab_tree_matcher --database_path "$work/vocab.db" \
  --VocabTreeMatching.vocab_tree_path "$work/tree.bin" \
  --VocabTreeMatching.num_images $((top_k + 1)) --SiftMatching.use_gpu 0
$metrics truth "$exhaustive" 0 >"$work/exhaustive.pairs"  # every pair

map_pairs() {  # map_pairs NAME: prints "registered error centre_rms_truth centre_rms_exhaustive"
  local name=$1 model reg err rms_t="-" rms_e="-"
  subset_db "$exhaustive" "$work/$name.pairs" "$work/map_$name.db"
  rm -rf "$work/map_$name"; mkdir -p "$work/map_$name"
  "$ours" mapper --database_path "$work/map_$name.db" --image_path "$images" \
    --output_path "$work/map_$name" >"$work/map_$name.log" 2>&1 || true
  model=$(largest_model "$ours" "$work/map_$name")
  [[ -z "$model" ]] && { echo "0 - - -"; return; }
  local stats; stats=$("$ours" model_analyzer --path "$model" 2>&1)
  reg=$(grep -oP 'Registered images: \K[0-9]+' <<<"$stats")
  err=$(grep -oP 'Mean reprojection error: \K[0-9.]+' <<<"$stats")
  [[ -n "$truth" ]] && read -r rms_t _ <<<"$(center_rms "$ours" "$model" "$truth")"
  if [[ -d "$work/map_exhaustive_txt" ]]; then
    read -r rms_e _ <<<"$(center_rms "$ours" "$model" "$work/map_exhaustive_txt")"
  fi
  echo "$reg $err $rms_t $rms_e"
}

num_images=$(sqlite3 "$features" 'SELECT COUNT(*) FROM images;')
declare -A mapped
for name in $to_map; do
  echo "[bench] mapper on the pairs of $name" >&2
  mapped[$name]=$(map_pairs "$name")
  if [[ $name == exhaustive ]]; then
    m=$(largest_model "$ours" "$work/map_exhaustive")
    mkdir -p "$work/map_exhaustive_txt"
    "$ours" model_converter --input_path "$m" --output_path "$work/map_exhaustive_txt" \
      --output_type TXT >/dev/null 2>&1
  fi
done

echo
echo "Features: $features ($num_images images); truth: exhaustive matching ($exhaustive)"
printf '| %-34s | %6s | %6s | %9s | %8s | %9s | %8s | %10s | %8s | %9s | %9s |\n' \
  method pairs "/image" precision "recall@5" "recall@10" "time (s)" registered "error px" "to truth" "to exh."
printf '|%s|%s|%s|%s|%s|%s|%s|%s|%s|%s|%s|\n' "$(printf -- '-%.0s' {1..36})" \
  -------- -------- ----------- ---------- ----------- ---------- ------------ ---------- ----------- -----------
row() {  # row LABEL PAIRS_NAME TIME_NAME
  local n p r5 r10 per reg err rt re
  read -r n p r5 r10 <<<"$($metrics strong "$work/$2.pairs" "$exhaustive" 5 10)"
  per=$(python3 -c "print(f'{2 * $n / $num_images:.1f}')")
  read -r reg err rt re <<<"${mapped[$2]:-- - - -}"
  printf '| %-34s | %6s | %6s | %9s | %8s | %9s | %8s | %10s | %8s | %9s | %9s |\n' \
    "$1" "$n" "$per" "$p" "$r5" "$r10" "$(seconds "$3")" "$reg" "$err" "$rt" "$re"
}
row "exhaustive_matcher" exhaustive none
row "vocab_tree_retriever (top $top_k, $vocab_words words)" vocab vocab_retriever
row "spatial_matcher (COLMAP defaults)" spatial spatial
row "VLAD top 20, far pairs vetoed by GPS" gps_vlad_top20 gps_vlad_top20
row "ours, priors off (paper)" ours_paper ours_paper
row "ours, defaults (priors on, expansion)" ours_priors ours_priors
[[ -n "${VARIANT_ARGS:-}" ]] && row "ours, $VARIANT_ARGS" ours_variant ours_variant
echo "Times: choosing the pairs (vocab tree: retrieval, without building the tree: $(seconds vocab_builder) s;"
echo "ours with priors: the whole matcher, matching and expansion included);"
echo "full runs with matching: vocab_tree_matcher $(seconds vocab_matcher) s, spatial_matcher $(seconds spatial) s (FULL=1)."
echo "Camera centres: RMS (m) after a similarity alignment, to the truth and to the exhaustive model."
