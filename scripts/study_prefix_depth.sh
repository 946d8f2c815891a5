#!/usr/bin/env bash
# What limits precision at a strong-partner recall target (issue 13): the
# VLAD ranking of every image (fixed top k, priors off, k = 1 .. images - 1)
# and tools/prefix_study.py on it against an exhaustively matched copy of the
# same features. Prints depth, feedback and oracle rows for the GPS, VLAD
# and fused rankings (docs/design.md, "What limits brighton's precision").
#
# usage: scripts/study_prefix_depth.sh FEATURES_DB EXHAUSTIVE_DB [--metres]
#   FEATURES_DB is only read (a scratch copy is retrieved on).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
db=${1:?usage: FEATURES_DB EXHAUSTIVE_DB [--metres]}
exhaustive=${2:?usage: FEATURES_DB EXHAUSTIVE_DB [--metres]}
shift 2
ours=${COLMAP_OURS:-$root/build/colmap}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$db" "$work/db.db"
n=$(sqlite3 "$work/db.db" "SELECT COUNT(*) FROM images;")
for k in $(seq 1 $((n - 1))); do
  "$ours" vlad_hnsw_matcher --database_path "$work/db.db" \
    --VladHnswMatching.retrieval_only 1 --VladHnswMatching.use_priors off \
    --VladHnswMatching.selection fixed --VladHnswMatching.fixed_num_neighbors "$k" \
    --VladHnswMatching.codebook_path "$work/codebook.bin" \
    --VladHnswMatching.match_list_path "$work/k$k.txt" >"$work/k$k.log" 2>&1 \
    || { echo "error: retrieval with top $k failed:" >&2; tail -5 "$work/k$k.log" >&2; exit 1; }
done
python3 "$root/tools/prefix_study.py" "$exhaustive" "$work" "$@"
