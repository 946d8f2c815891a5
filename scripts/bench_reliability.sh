#!/usr/bin/env bash
# What the crash-safety guarantees cost, on one features-only database, in
# one run: vlad_hnsw_matcher committing every block_size pairs (default 100)
# vs everything in one block (like the earlier all-in-one transaction), and
# the time of the database check before COLMAP opens the file.
#
# usage: scripts/bench_reliability.sh DB WORK [MATCHER OPTIONS...]
# env:   COLMAP  the built colmap (default build/colmap)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
colmap=${COLMAP:-$root/build/colmap}
db=${1:?usage: bench_reliability.sh DB WORK [OPTIONS...]}
work=${2:?usage: bench_reliability.sh DB WORK [OPTIONS...]}
shift 2
mkdir -p "$work"

run() {
  local name=$1 block=$2; shift 2
  cp "$db" "$work/$name.db"
  /usr/bin/time -f "%e %M" -o "$work/$name.time" \
    "$colmap" vlad_hnsw_matcher --database_path "$work/$name.db" \
    --VladHnswMatching.block_size "$block" "$@" >"$work/$name.log" 2>&1
  read -r seconds kib <"$work/$name.time"
  local check matching
  check=$(grep -oP '^Database check: \K[0-9.]+' "$work/$name.log")
  matching=$(grep -oP '^Matching: .* in \K[0-9.]+' "$work/$name.log")
  printf '| %s | %s | %s | %s | %s | %s |\n' "$name" "$block" "$seconds" \
    "$matching" "$check" "$((kib / 1024))"
}

echo "| run | block_size | total s | matching s | database check s | peak MiB |"
echo "|---|---|---|---|---|---|"
run per_block 100 "$@"
run one_block 100000000 "$@"
for name in per_block one_block; do
  echo "$name: $(sqlite3 "$work/$name.db" 'SELECT COUNT(*) FROM matches;') pairs matched," \
       "$(sqlite3 "$work/$name.db" 'SELECT COUNT(*) FROM two_view_geometries WHERE rows >= 15;') verified"
done
