#!/usr/bin/env bash
# Side-by-side match-pair retrieval benchmark on one features-only COLMAP
# database: COLMAP 3.8's vocabulary tree (stock Debian binary) against our
# vlad_hnsw_matcher, with exhaustive matching as the ground truth (a pair is
# positive with >= 15 verified inliers).
#
# usage: scripts/bench_retrieval.sh DATABASE [WORKDIR]
# env:   COLMAP_STOCK (default /usr/bin/colmap), COLMAP_OURS (default
#        build/colmap), TOP_K vocab-tree images per query (default 30),
#        VOCAB_WORDS vocabulary size (default 65536, COLMAP's default),
#        TRUTH_DB a copy of DATABASE already exhaustively matched (skips that
#        step; its time is then not reported), TRANSITIVE the numbers of
#        match-graph expansion rounds of extra full runs of ours (default
#        "1 2"; "" for none)
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
db=${1:?usage: bench_retrieval.sh DATABASE [WORKDIR]}
work=${2:-$(mktemp -d)}
stock=${COLMAP_STOCK:-/usr/bin/colmap}
ours=${COLMAP_OURS:-$root/build/colmap}
top_k=${TOP_K:-30}
vocab_words=${VOCAB_WORDS:-65536}
transitive=${TRANSITIVE-1 2}
metrics="python3 $root/tools/pair_metrics.py"
mkdir -p "$work"

source "$root/tools/common.sh"  # timed, seconds, peak_mib, fresh_copy
require_features_only

if [[ -n "${TRUTH_DB:-}" ]]; then
  $metrics truth "$TRUTH_DB" >"$work/truth.pairs"
else
  echo "[bench] ground truth: exhaustive_matcher" >&2
  fresh_copy truth
  timed exhaustive "$ours" exhaustive_matcher --database_path "$work/truth.db" \
    --SiftMatching.use_gpu 0
  $metrics truth "$work/truth.db" >"$work/truth.pairs"
fi

echo "[bench] vocab_tree_builder ($vocab_words words)" >&2
fresh_copy vocab
timed vocab_builder "$stock" vocab_tree_builder --database_path "$work/vocab.db" \
  --vocab_tree_path "$work/tree.bin" --num_visual_words "$vocab_words"
echo "[bench] vocab_tree_retriever" >&2
timed vocab_retriever "$stock" vocab_tree_retriever --database_path "$work/vocab.db" \
  --vocab_tree_path "$work/tree.bin" --num_images $((top_k + 1))
$metrics retriever "$work/vocab_retriever.log" "$top_k" >"$work/vocab.pairs"
echo "[bench] vocab_tree_matcher" >&2
timed vocab_matcher "$stock" vocab_tree_matcher --database_path "$work/vocab.db" \
  --VocabTreeMatching.vocab_tree_path "$work/tree.bin" \
  --VocabTreeMatching.num_images $((top_k + 1)) --SiftMatching.use_gpu 0

echo "[bench] vlad_hnsw_matcher" >&2
fresh_copy ours
timed ours_retrieval "$ours" vlad_hnsw_matcher --database_path "$work/ours.db" \
  --VladHnswMatching.retrieval_only 1 --VladHnswMatching.match_list_path "$work/ours.pairs"
timed ours_fixed "$ours" vlad_hnsw_matcher --database_path "$work/ours.db" \
  --VladHnswMatching.retrieval_only 1 --VladHnswMatching.selection fixed \
  --VladHnswMatching.fixed_num_neighbors "$top_k" \
  --VladHnswMatching.match_list_path "$work/ours_fixed.pairs"
timed ours_matcher "$ours" vlad_hnsw_matcher --database_path "$work/ours.db"
for rounds in $transitive; do
  fresh_copy "ours_t$rounds"
  timed "ours_t$rounds" "$ours" vlad_hnsw_matcher --database_path "$work/ours_t$rounds.db" \
    --VladHnswMatching.expansion_rounds "$rounds"
done
# What each full run matched (precision / recall of the matched pairs).
for name in vocab ours $(for r in $transitive; do echo "ours_t$r"; done); do
  $metrics matched "$work/$name.db" >"$work/${name}_matched.pairs"
done

num_images=$(sqlite3 "$db" 'SELECT COUNT(*) FROM images;')
echo
echo "Database: $db ($num_images images, $(wc -l <"$work/truth.pairs") true pairs)"
printf '| %-44s | %9s | %8s | %6s | %9s | %6s |\n' method "time (s)" "peak MiB" pairs precision recall
printf '|%s|%s|%s|%s|%s|%s|\n' "$(printf -- '-%.0s' {1..46})" ----------- ---------- -------- ----------- --------
row() {  # row LABEL TIMED_NAME PAIRS_FILE
  local score="- - -"
  [[ -n "$3" ]] && score=$($metrics score "$3" "$work/truth.pairs")
  read -r n p r <<<"$score"
  printf '| %-44s | %9s | %8s | %6s | %9s | %6s |\n' "$1" "$(seconds "$2")" "$(peak_mib "$2")" "$n" "$p" "$r"
}
row "vocab_tree_builder ($vocab_words words, not in retrieval)" vocab_builder ""
row "vocab_tree_retriever (top $top_k)" vocab_retriever "$work/vocab.pairs"
row "vlad_hnsw_matcher retrieval-only (adaptive)" ours_retrieval "$work/ours.pairs"
row "vlad_hnsw_matcher retrieval-only (top $top_k)" ours_fixed "$work/ours_fixed.pairs"
# The vocabulary tree at the same pair budget as our adaptive selection: the
# top-K per image whose pair count is closest to ours, from the same run.
our_count=$(wc -l <"$work/ours.pairs")
budget=1 best_gap=""
for k in $(seq 1 "$top_k"); do
  count=$($metrics retriever "$work/vocab_retriever.log" "$k" | wc -l)
  gap=$(( count > our_count ? count - our_count : our_count - count ))
  if [[ -z "$best_gap" || $gap -lt $best_gap ]]; then budget=$k best_gap=$gap; fi
done
$metrics retriever "$work/vocab_retriever.log" "$budget" >"$work/vocab_budget.pairs"
row "vocab_tree_retriever (top $budget, our budget)" vocab_retriever "$work/vocab_budget.pairs"
row "vocab_tree_matcher (top $top_k, with matching)" vocab_matcher "$work/vocab_matched.pairs"
row "vlad_hnsw_matcher (adaptive, with matching)" ours_matcher "$work/ours_matched.pairs"
for rounds in $transitive; do
  row "vlad_hnsw_matcher + $rounds expansion round(s)" "ours_t$rounds" "$work/ours_t${rounds}_matched.pairs"
done
[[ -f "$work/exhaustive.time" ]] && row "exhaustive_matcher (ground truth)" exhaustive ""
ratio=$(python3 -c "print(f'{$(seconds vocab_retriever) / max($(seconds ours_retrieval), 1e-3):.1f}')")
echo "Retrieval speed-up over vocab_tree_retriever: ${ratio}x"
grep -h '^Elapsed: read' "$work/ours_retrieval.log" | sed 's/^/ours: /'
