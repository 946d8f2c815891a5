#!/usr/bin/env bash
# Pairs at scale (issue 13), where exhaustive matching is out of reach: each
# method's pairs on one features-only database of a generated survey, scored
# against the survey's true footprints (tools/footprint_overlap.py):
#   verified   share of the matched pairs with >= 15 verified inliers (the
#              runs that match: wasted matching time);
#   precision  share of the pairs whose footprints overlap by >= 20 %;
#   recall     share of those pairs chosen;
#   recall@K   share of the union of each image's K pairs of largest
#              overlap that were chosen (the strong-partner recall of
#              bench_priors.sh, with the footprint in place of the inliers).
# Our matcher runs whole (retrieval, pretest, matching, expansion, top-up)
# for its time; the other rows choose pairs only.
#
# usage: scripts/bench_pairs_at_scale.sh FEATURES_DB TRUTH_DIR [WORKDIR]
#   TRUTH_DIR  survey_simulator's truth/ (a text model of the true cameras)
# env: COLMAP_OURS (build/colmap), VARIANT_ARGS (our whole matcher with
#      these options as one more row)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
db=${1:?usage: bench_pairs_at_scale.sh FEATURES_DB TRUTH_DIR [WORKDIR]}
truth=${2:?usage: bench_pairs_at_scale.sh FEATURES_DB TRUTH_DIR [WORKDIR]}
work=${3:-$(mktemp -d)}
ours=${COLMAP_OURS:-$root/build/colmap}
metrics="python3 $root/tools/pair_metrics.py"
source "$root/tools/common.sh"
mkdir -p "$work"
require_features_only

# run_full NAME OPTIONS...: our whole matcher; its pairs are every pair it
# matched, NAME.verified those that verified.
run_full() {
  echo "[bench] $1: vlad_hnsw_matcher ${*:2}" >&2
  ours_matcher "$1" "$db" "${@:2}"
  $metrics truth "$work/$1.db" >"$work/$1.verified"
}
# retrieve NAME OPTIONS...: our retrieval only.
retrieve() {
  echo "[bench] $1: vlad_hnsw_matcher (retrieval only) ${*:2}" >&2
  ours_retrieval "$1" "$db" "${@:2}"
}

# No pretest, no top-up: the options that turn off what is not the paper's.
no_pretest=(--VladHnswMatching.pretest_retrieved 0 --VladHnswMatching.topup_min_partners 0)
run_full defaults
run_full no_pretest "${no_pretest[@]}"
run_full paper --VladHnswMatching.use_priors off --VladHnswMatching.expansion_rounds 0 \
  "${no_pretest[@]}"
# shellcheck disable=SC2086  # the options are words
[[ -n "${VARIANT_ARGS:-}" ]] && run_full variant $VARIANT_ARGS
retrieve gps_vlad_top20 --VladHnswMatching.use_priors on --VladHnswMatching.selection fixed \
  --VladHnswMatching.fixed_num_neighbors 20
$metrics spatial "$db" >"$work/spatial.pairs"

num_images=$(sqlite3 "$db" 'SELECT COUNT(*) FROM images;')
echo
echo "Features: $db ($num_images images); truth: footprints overlapping >= 20 % ($truth)"
printf '| %-44s | %6s | %6s | %8s | %9s | %6s | %8s | %9s | %8s | %8s |\n' \
  method pairs "/image" verified precision recall "recall@5" "recall@10" "time (s)" "peak MiB"
printf '|%s|%s|%s|%s|%s|%s|%s|%s|%s|%s|\n' "$(printf -- '-%.0s' {1..46})" \
  -------- -------- ---------- ----------- -------- ---------- ----------- ---------- ----------
row() {  # row LABEL NAME
  local n p r q1 q2 q3 t r5 r10 per verified="-" time="-" peak="-"
  read -r n p r t q1 q2 q3 r5 r10 <<<"$(python3 "$root/tools/footprint_overlap.py" "$truth" "$work/$2.pairs" 5 10)"
  per=$(python3 -c "print(f'{2 * $n / $num_images:.1f}')")
  if [[ -f "$work/$2.verified" && $n -gt 0 ]]; then
    verified=$(python3 -c "print(f'{$(wc -l <"$work/$2.verified") / $n:.3f}')")
  fi
  [[ -f "$work/$2.time" ]] && time=$(seconds "$2") peak=$(peak_mib "$2")
  printf '| %-44s | %6s | %6s | %8s | %9s | %6s | %8s | %9s | %8s | %8s |\n' \
    "$1" "$n" "$per" "$verified" "$p" "$r" "$r5" "$r10" "$time" "$peak"
}
row "ours, defaults (priors, expansion, pretest)" defaults
row "ours, no pretest or top-up (2026-12-20)" no_pretest
row "ours, priors off (the paper's method)" paper
[[ -n "${VARIANT_ARGS:-}" ]] && row "ours, $VARIANT_ARGS" variant
row "VLAD top 20, far pairs vetoed by GPS" gps_vlad_top20
row "spatial_matcher's rule (50 nearest, 100 m)" spatial
echo "Times: our whole matcher (retrieval, pretest, matching, expansion, top-up); the retrieval-only row: retrieval."
