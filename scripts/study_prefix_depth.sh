#!/usr/bin/env bash
# What limits precision at a strong-partner recall target (issue 13): the
# VLAD ranking of every image (fixed top k, priors off, k = 1 .. images - 1)
# and tools/prefix_study.py on it against an exhaustively matched copy of the
# same features. Prints depth, feedback and oracle rows for the GPS, VLAD
# and fused rankings (docs/design.md, "What limits brighton's precision").
#
# usage: scripts/study_prefix_depth.sh FEATURES_DB EXHAUSTIVE_DB [prefix_study.py options]
#   e.g. --across_scale 2 --gates 2,2.5,3 (tools/prefix_study.py -h).
#   FEATURES_DB is only read (a scratch copy is retrieved on). With
#   RANKS_DIR=DIR the match lists are kept there, and reused by a later run.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
db=${1:?usage: FEATURES_DB EXHAUSTIVE_DB [prefix_study.py options]}
exhaustive=${2:?usage: FEATURES_DB EXHAUSTIVE_DB [prefix_study.py options]}
shift 2
ours=${COLMAP_OURS:-$root/build/colmap}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
work=${RANKS_DIR:-$tmp}
mkdir -p "$work"
cp "$db" "$tmp/db.db"
n=$(sqlite3 "$tmp/db.db" "SELECT COUNT(*) FROM images;")
for k in $(seq 1 $((n - 1))); do
  [[ -s "$work/k$k.txt" ]] && continue
  "$ours" vlad_hnsw_matcher --database_path "$tmp/db.db" \
    --VladHnswMatching.retrieval_only 1 --VladHnswMatching.use_priors off \
    --VladHnswMatching.selection fixed --VladHnswMatching.fixed_num_neighbors "$k" \
    --VladHnswMatching.codebook_path "$tmp/codebook.bin" \
    --VladHnswMatching.match_list_path "$work/k$k.txt" >"$tmp/k$k.log" 2>&1 \
    || { echo "error: retrieval with top $k failed:" >&2; tail -5 "$tmp/k$k.log" >&2; exit 1; }
done
python3 "$root/tools/prefix_study.py" "$exhaustive" "$work" "$@"
