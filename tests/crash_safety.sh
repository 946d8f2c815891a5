#!/usr/bin/env bash
# kill -9 at seeded random moments: vlad_hnsw_matcher 10 times during
# matching and its expansion round, parallel_mapper 5 times. After each kill
# the database is consistent; the rerun completes; the matcher's final pairs
# equal those of an uninterrupted run, and parallel_mapper's output is either
# empty or complete models, then the full model after the rerun.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
make_survey "$work" 3 6 21
base=$work/base.db
mv "$work/db.db" "$base"
args=(--VladHnswMatching.selection fixed --VladHnswMatching.fixed_num_neighbors 5
      --VladHnswMatching.transitive_iterations 1
      --VladHnswMatching.transitive_max_pairs_per_image 3
      --VladHnswMatching.block_size 4 --SiftMatching.num_threads 1)
match() { "$COLMAP" vlad_hnsw_matcher --database_path "$1" "${args[@]}"; }

# delays SEED N MAX: N seeded random delays in [0, MAX) seconds.
delays() { python3 -c "import random; r = random.Random($1); print(' '.join('%.2f' % r.uniform(0, $3) for _ in range($2)))"; }
now() { date +%s.%N; }

# The uninterrupted reference run, timed from its first block to its end.
cp "$base" "$work/ref.db"
match "$work/ref.db" >"$work/ref.log" 2>&1 &
pid=$!
wait_for_line "Matching block \[1/" "$work/ref.log"
t0=$(now)
wait "$pid"
span=$(python3 -c "print($(now) - $t0)")
matched_pairs "$work/ref.db" >"$work/ref.pairs"
echo "reference: $(wc -l <"$work/ref.pairs") pairs matched, matching took ${span} s"
check "the reference run expanded" grep -q "^Expansion 1: " "$work/ref.log"

survived=0 tried=0 in_expansion=0
for d in $(delays 7 10 "$span"); do
  tried=$((tried + 1))
  cp "$base" "$work/k.db"; rm -f "$work/k.db-wal" "$work/k.db-shm"
  match "$work/k.db" >"$work/k.log" 2>&1 &
  pid=$!
  wait_for_line "Matching block \[1/" "$work/k.log"
  sleep "$d"
  kill -9 "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  grep -q "Match-graph expansion" "$work/k.log" && in_expansion=$((in_expansion + 1))
  kept=$(sqlite3 "$work/k.db" 'SELECT COUNT(*) FROM matches;')
  ok=1
  db_consistent "$work/k.db" || { ok=0; fail "kill $tried after ${d} s: database inconsistent"; }
  match "$work/k.db" >"$work/k2.log" 2>&1 || { ok=0; fail "kill $tried: rerun failed"; }
  db_consistent "$work/k.db" || { ok=0; fail "kill $tried: inconsistent after the rerun"; }
  if ! cmp -s "$work/ref.pairs" <(matched_pairs "$work/k.db"); then
    ok=0; fail "kill $tried after ${d} s: final pairs differ from the reference"
    diff "$work/ref.pairs" <(matched_pairs "$work/k.db") | head -5
  fi
  echo "kill $tried after ${d} s: $kept pairs kept; rerun: $(grep -E '^(Matching|Expansion 1): ' "$work/k2.log" | tr '\n' ' ')"
  survived=$((survived + ok))
done
echo "vlad_hnsw_matcher kills survived: $survived / $tried ($in_expansion in the expansion round)"
check "every matcher kill survived ($survived / $tried)" test "$survived" -eq "$tried"
check "some kills hit the expansion round ($in_expansion)" test "$in_expansion" -ge 1

# parallel_mapper: killed at random moments, then rerun with --overwrite 1.
pm() {
  "$COLMAP" parallel_mapper --database_path "$work/ref.db" --image_path "$work/survey/images" \
    --output_path "$1" --overwrite 1 --ParallelMapping.max_cluster_size 8 \
    --ParallelMapping.image_overlap 4 --Mapper.min_model_size 6
}
num_images=$(sqlite3 "$work/ref.db" "SELECT COUNT(*) FROM images;")
before=$(sha "$work/ref.db")
t0=$(now)
pm "$work/pm_ref" >"$work/pm_ref.log" 2>&1
pm_span=$(python3 -c "print($(now) - $t0)")
echo "parallel_mapper uninterrupted: ${pm_span} s"
survived=0 tried=0
for d in $(delays 11 5 "$pm_span"); do
  tried=$((tried + 1))
  rm -rf "$work/pm"
  pm "$work/pm" >"$work/pm.log" 2>&1 &
  pid=$!
  sleep "$d"
  kill -9 "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  ok=1
  for m in "$work"/pm/[0-9]*; do
    [[ -d $m ]] || continue
    "$COLMAP" model_analyzer --path "$m" >/dev/null 2>&1 || { ok=0; fail "kill $tried: $m is not a complete model"; }
  done
  pm "$work/pm" >"$work/pm2.log" 2>&1 || { ok=0; fail "kill $tried: rerun failed"; }
  registered=$("$COLMAP" model_analyzer --path "$work/pm/0" 2>&1 | grep -oP 'Registered images: \K[0-9]+' || echo 0)
  [[ $registered -eq $num_images ]] || { ok=0; fail "kill $tried: $registered of $num_images registered after the rerun"; }
  [[ ! -e $work/pm/.colmap_ext-staging ]] || { ok=0; fail "kill $tried: staging folder left after the rerun"; }
  echo "parallel_mapper kill $tried after ${d} s: rerun registered $registered of $num_images"
  survived=$((survived + ok))
done
echo "parallel_mapper kills survived: $survived / $tried"
check "every parallel_mapper kill survived ($survived / $tried)" test "$survived" -eq "$tried"
check "parallel_mapper left the database byte-identical" test "$before" = "$(sha "$work/ref.db")"
finish
