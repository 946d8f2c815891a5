#!/usr/bin/env bash
# kill -9 at seeded random moments: vlad_hnsw_matcher 7 times while the
# retrieved pairs are matched and 3 times in its expansion round (aimed at a
# block of each, read from its output as it is written), parallel_mapper 5
# times. After each kill
# the database is consistent and the rerun completes; the matcher's final
# pairs are exactly those an uninterrupted run matches, and parallel_mapper's
# output holds only complete models,
# then after the rerun the full model.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# Few features per image, so that matching and mapping are quick.
MAX_FEATURES=800 make_survey "$work" 3 5 21
base=$work/base.db
mv "$work/db.db" "$base"
# Without the pretest and the top-up, so that the pairs matched are the
# retrieved ones and the expansion's (the counts below); e2e_vlad_hnsw_matcher
# reruns the defaults.
args=(--VladHnswMatching.selection fixed --VladHnswMatching.fixed_num_neighbors 5
      --VladHnswMatching.expansion_rounds 1
      --VladHnswMatching.pretest_retrieved 0 --VladHnswMatching.topup_min_partners 0
      --VladHnswMatching.block_size 4)
match() { "$COLMAP" vlad_hnsw_matcher --database_path "$1" "${args[@]}" "${@:2}"; }

# delays SEED N MIN MAX: N seeded random delays in [MIN, MAX) seconds;
# ints SEED N MIN MAX: N seeded random integers in [MIN, MAX].
delays() { python3 -c "import random; r = random.Random($1); print(' '.join('%.3f' % r.uniform($3, $4) for _ in range($2)))"; }
ints() { python3 -c "import random; r = random.Random($1); print(' '.join(str(r.randint($3, $4)) for _ in range($2)))"; }
now() { date +%s.%N; }

# kill_in_block LOG START BLOCKS DELAY CMD...: runs CMD, its output to LOG,
# and kill -9s it DELAY seconds after the BLOCKS-th "Matching block" line
# that follows the first line containing START (after START itself when
# BLOCKS is 0). Each such line is printed once its block is committed, so
# the kill lands in block BLOCKS + 1 or just after it. The output is read
# through a pipe as it is written: a delay timed from polling the log
# arrived after the whole expansion round on a loaded CI machine.
kill_in_block() {
  local log=$1 start=$2 blocks=$3 delay=$4 fifo pid line seen=-1 killed=0
  shift 4
  fifo=$(mktemp -u "$work/fifo.XXXXXX")
  mkfifo "$fifo"
  "$@" >"$fifo" 2>&1 &
  pid=$!  # the command itself: a simple command run with & is exec'ed
  : >"$log"
  while IFS= read -r line; do
    printf '%s\n' "$line" >>"$log"
    [[ $killed -eq 1 ]] && continue
    if [[ $seen -lt 0 ]]; then
      [[ $line == *"$start"* ]] && seen=0
    elif [[ $line == "Matching block ["* ]]; then
      seen=$((seen + 1))
    fi
    if [[ $seen -eq $blocks ]]; then
      sleep "$delay"
      kill -9 "$pid" 2>/dev/null || true
      killed=1
    fi
  done <"$fifo"
  wait "$pid" 2>/dev/null || true
  rm -f "$fifo"
}

# blocks_in LOG FROM [TO]: the "Matching block" lines of LOG from the line
# that starts with FROM to the one that starts with TO (or the end).
blocks_in() {
  local to=${3:+/^$3/}
  sed -n "/^$2/,${to:-\$}p" "$1" | grep -c '^Matching block \['
}

# The uninterrupted reference run.
cp "$base" "$work/ref.db"
t0=$(now)
"$COLMAP" vlad_hnsw_matcher --database_path "$work/ref.db" "${args[@]}" \
  --VladHnswMatching.match_list_path "$work/ref_list.txt" \
  --VladHnswMatching.summary_path "$work/ref.json" >"$work/ref.log" 2>&1
span=$(python3 -c "print($(now) - $t0)")
# Its blocks in each round.
first_blocks=$(blocks_in "$work/ref.log" "Matching and verifying" "Match-graph expansion")
expansion_blocks=$(blocks_in "$work/ref.log" "Match-graph expansion")
matched_pairs "$work/ref.db" >"$work/ref.pairs"
echo "reference: $(wc -l <"$work/ref.pairs") pairs matched in $first_blocks + $expansion_blocks blocks, ${span} s"
check "the reference run expanded" \
  test "$(json_value "$work/ref.json" 'd["stages"][1]["matched_now"] > 0')" = true
check "... in at least 5 blocks" test "$expansion_blocks" -ge 5

# What a resumed run must get: the retrieved pairs (retrieval is
# deterministic), the expansion round that the committed verifications call
# for (a further run matches nothing more), no pair beyond those, and so the
# pairs of the uninterrupted reference exactly: our matcher seeds RANSAC by
# the pair, so inlier counts, which rank the expansion candidates, do not
# depend on the run (colmap_ext/matching/exact_matcher.cc).
expected_retrieved=$(wc -l <"$work/ref_list.txt")
survived=0 tried=0 in_expansion=0
# kill_trial N BLOCKS DELAY START: one kill, DELAY seconds after block
# BLOCKS of the round whose heading contains START (kill_in_block), and its
# checks; false on any failure. A kill counts as one in the expansion round
# when the round had started and the run had not finished (COLMAP's timer
# prints "Elapsed time" last).
kill_trial() {
  local n=$1 b=$2 d=$3 start=$4 kept expanded num_matched differ
  cp "$base" "$work/k.db"; rm -f "$work/k.db-wal" "$work/k.db-shm"
  kill_in_block "$work/k.log" "$start" "$b" "$d" \
    "$COLMAP" vlad_hnsw_matcher --database_path "$work/k.db" "${args[@]}"
  if grep -q "Match-graph expansion" "$work/k.log" && ! grep -q "Elapsed time" "$work/k.log"; then
    in_expansion=$((in_expansion + 1))
  fi
  kept=$(sqlite3 "$work/k.db" 'SELECT COUNT(*) FROM matches;')
  db_consistent "$work/k.db" || { fail "kill $n after $d s: database inconsistent"; return 1; }
  match "$work/k.db" --VladHnswMatching.match_list_path "$work/k_list.txt" \
    --VladHnswMatching.summary_path "$work/k2.json" >"$work/k2.log" 2>&1 \
    || { fail "kill $n: rerun failed"; tail -5 "$work/k2.log"; return 1; }
  db_consistent "$work/k.db" || { fail "kill $n: inconsistent after the rerun"; return 1; }
  cmp -s "$work/ref_list.txt" "$work/k_list.txt" || { fail "kill $n: other pairs retrieved"; return 1; }
  # The expansion round and its follow-ups (images still finding strong
  # partners), as the uninterrupted run had them.
  expanded=$(json_value "$work/k2.json" 'sum(x["pairs"] for x in d["stages"][1:])')
  num_matched=$(sqlite3 "$work/k.db" 'SELECT COUNT(*) FROM matches;')
  [[ $num_matched -eq $((expected_retrieved + expanded)) ]] \
    || { fail "kill $n: $num_matched pairs matched, not $expected_retrieved + $expanded"; return 1; }
  match "$work/k.db" --VladHnswMatching.summary_path "$work/k3.json" >"$work/k3.log" 2>&1
  [[ $(json_value "$work/k3.json" 'len(d["stages"]) >= 2 and all(x["matched_now"] == 0 for x in d["stages"])') == true ]] \
    || { fail "kill $n: a further run still matched pairs"; return 1; }
  differ=$(LC_ALL=C comm -3 "$work/ref.pairs" <(matched_pairs "$work/k.db") | wc -l)
  echo "kill $n, $d s after block $b of \"$start\": $kept pairs kept; rerun matched the rest, $expanded expansion pairs;" \
       "$differ pair(s) differ from the uninterrupted run"
  [[ $differ -eq 0 ]] \
    || { fail "kill $n: $differ pairs differ from the uninterrupted run"; return 1; }
}
# 7 kills while the retrieved pairs are matched, each after a seeded block
# of that round (the last one may land between the rounds) and within about
# one block's time; then kills in the expansion round, at least 3 blocks
# before its end, until 3 have landed in it, at most 6 tries.
delay_max=0.02
set -- $(delays 7 7 0 "$delay_max")
for b in $(ints 7 7 0 $((first_blocks - 1))); do
  tried=$((tried + 1))
  if kill_trial "$tried" "$b" "$1" "Matching and verifying"; then survived=$((survived + 1)); fi
  shift
done
in_expansion=0
set -- $(delays 8 6 0 "$delay_max")
for b in $(ints 8 6 0 $((expansion_blocks - 4))); do
  [[ $in_expansion -ge 3 ]] && break
  tried=$((tried + 1))
  if kill_trial "$tried" "$b" "$1" "Match-graph expansion"; then survived=$((survived + 1)); fi
  shift
done
echo "vlad_hnsw_matcher kills survived: $survived / $tried ($in_expansion in the expansion round)"
check "every matcher kill survived ($survived / $tried)" test "$survived" -eq "$tried"
check "kills hit the expansion round ($in_expansion)" test "$in_expansion" -ge 3

# parallel_mapper: killed at random moments, then the same command again,
# which must reuse the clusters the killed run had finished (its workspace),
# remove what it left half-written and write the uninterrupted run's model,
# byte for byte.
pm_args=(--database_path "$work/ref.db" --image_path "$work/survey/images"
         --ParallelMapping.max_cluster_size 6 --ParallelMapping.image_overlap 3
         --Mapper.min_model_size 5)
pm() { "$COLMAP" parallel_mapper "${pm_args[@]}" --output_path "$1" "${@:2}"; }
num_images=$(sqlite3 "$work/ref.db" "SELECT COUNT(*) FROM images;")
before=$(sha "$work/ref.db")
t0=$(now)
pm "$work/pm_ref" >"$work/pm_ref.log" 2>&1
pm_span=$(python3 -c "print($(now) - $t0)")
echo "parallel_mapper uninterrupted: ${pm_span} s"
survived=0 tried=0 total_reused=0 total_planted=0
for d in $(delays 11 5 0 "$pm_span"); do
  tried=$((tried + 1))
  rm -rf "$work/pm"
  "$COLMAP" parallel_mapper "${pm_args[@]}" --output_path "$work/pm" >"$work/pm.log" 2>&1 &
  pid=$!
  sleep "$d"
  kill -9 "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  ok=1
  finished=$(find "$work/pm/workspace" -maxdepth 1 -regextype posix-extended -regex '.*/cluster_[0-9]+' 2>/dev/null | wc -l)
  state="$(find "$work/pm" -maxdepth 1 -name '[0-9]*' 2>/dev/null | wc -l) model folder(s),"
  state+=" $finished finished cluster(s)"
  [[ -d $work/pm/.colmap_ext-staging ]] && state+=", a staging folder"
  for m in "$work"/pm/[0-9]*; do
    [[ -d $m ]] || continue
    "$COLMAP" model_analyzer --path "$m" >/dev/null 2>&1 || { ok=0; fail "kill $tried: $m is not a complete model"; }
  done
  # What a kill while a cluster is saved leaves: its folder, half-written.
  planted=0
  if [[ -f $work/pm/workspace/manifest.txt ]]; then
    mkdir -p "$work/pm/workspace/cluster_0.tmp-99999/0"
    planted=1
  fi
  pm "$work/pm" >"$work/pm2.log" 2>&1 || { ok=0; fail "kill $tried: rerun failed"; tail -3 "$work/pm2.log"; }
  leftovers=$(find "$work/pm" -name '*.tmp-*' | wc -l)
  [[ $leftovers -eq 0 ]] || { ok=0; fail "kill $tried: $leftovers half-written entries left after the rerun"; }
  if [[ $planted -eq 1 ]]; then
    grep -q "half-written file(s) or folder(s) left by a killed run" "$work/pm2.log" \
      || { ok=0; fail "kill $tried: the rerun did not say it removed the half-written folder"; }
    total_planted=$((total_planted + 1))
  fi
  reused=$(json_value "$work/pm/summary.json" 'len([c for c in d["clusters"] if c["reused"]])')
  [[ $reused -eq $finished ]] || { ok=0; fail "kill $tried: $finished clusters were finished, $reused reused"; }
  registered=$(num_registered "$COLMAP" "$work/pm/0")
  [[ $registered -eq $num_images ]] || { ok=0; fail "kill $tried: $registered of $num_images registered after the rerun"; }
  [[ ! -e $work/pm/.colmap_ext-staging ]] || { ok=0; fail "kill $tried: staging folder left after the rerun"; }
  same_model "$work/pm/0" "$work/pm_ref/0" || { ok=0; fail "kill $tried: the rerun's model differs from the uninterrupted run's"; }
  echo "parallel_mapper kill $tried after ${d} s: left $state; rerun reused $reused," \
       "registered $registered of $num_images"
  total_reused=$((total_reused + reused))
  survived=$((survived + ok))
done
echo "parallel_mapper kills survived: $survived / $tried"
check "every parallel_mapper kill survived ($survived / $tried)" test "$survived" -eq "$tried"
check "reruns reused finished clusters ($total_reused)" test "$total_reused" -ge 1
check "reruns removed the half-written cluster folders of killed runs ($total_planted)" \
  test "$total_planted" -ge 1
pm "$work/pm" >"$work/pm3.log" 2>&1
check "a rerun of a finished run maps nothing again" \
  test "$(json_value "$work/pm/summary.json" 'all(c["reused"] for c in d["clusters"]) and d["partition_reused"]')" = true
pm "$work/pm" --ParallelMapping.tie_max_points_per_image 100 >"$work/pm3b.log" 2>&1
check "a changed refinement option reuses every cluster and the partition" \
  test "$(json_value "$work/pm/summary.json" 'all(c["reused"] for c in d["clusters"]) and d["partition_reused"]')" = true
"$COLMAP" parallel_mapper "${pm_args[@]}" --output_path "$work/pm" \
  --ParallelMapping.init_num_trials 3 >"$work/pm4.log" 2>&1 || true
check "changed cluster options under the workspace are refused" grep -q "holds a run of other inputs" "$work/pm4.log"
"$COLMAP" parallel_mapper "${pm_args[@]}" --output_path "$work/pm" \
  --random_seed 7 >"$work/pm4b.log" 2>&1 || true
check "... and so is another --random_seed (the clusters' RANSAC draws)" \
  grep -q "holds a run of other inputs" "$work/pm4b.log"
pm "$work/pm" --overwrite 1 >"$work/pm5.log" 2>&1
check "--overwrite 1 maps afresh" \
  test "$(json_value "$work/pm/summary.json" 'any(c["reused"] for c in d["clusters"]) or d["partition_reused"]')" = false

# The same mapping one stage per job, as a batch scheduler runs it
# (scripts/slurm_parallel_mapper.sh): partition, each cluster, merge.
staged=$work/staged
pm "$staged" --ParallelMapping.stage partition >"$work/st_partition.log" 2>&1
n=$(grep -c '^cluster ' "$staged/workspace/partition.txt")
check "stage partition stores $n clusters and maps none" \
  bash -c "test $n -ge 3 && ! ls '$staged/workspace' | grep -q '^cluster_'"
for k in $(seq 0 $((n - 1))); do
  pm "$staged" --ParallelMapping.stage cluster --ParallelMapping.cluster_index "$k" \
    >"$work/st_cluster$k.log" 2>&1
done
check "stage cluster stores each cluster" \
  test "$(ls -d "$staged"/workspace/cluster_* | wc -l)" -eq "$n"
pm "$staged" --ParallelMapping.stage merge >"$work/st_merge.log" 2>&1
check "stage merge reuses every cluster" \
  test "$(json_value "$staged/summary.json" 'len([c for c in d["clusters"] if c["reused"]])')" -eq "$n"
registered=$("$COLMAP" model_analyzer --path "$staged/0" 2>&1 | grep -oP 'Registered images: \K[0-9]+' || echo 0)
check "stage by stage: every image registered ($registered of $num_images)" test "$registered" -eq "$num_images"
check "stage by stage: the uninterrupted run's model, byte for byte" same_model "$staged/0" "$work/pm_ref/0"
status=0
pm "$work/nopartition" --ParallelMapping.stage cluster --ParallelMapping.cluster_index 0 \
  >"$work/st_bad.log" 2>&1 || status=$?
check "stage cluster without a partition is refused" \
  bash -c "test $status -eq 1 && grep -q 'run the partition stage first' '$work/st_bad.log'"
status=0
pm "$staged" --ParallelMapping.stage clusters >"$work/st_typo.log" 2>&1 || status=$?
check "a mistyped stage names the allowed ones" \
  bash -c "test $status -eq 1 && grep -q 'not one of: all, partition, cluster, merge' '$work/st_typo.log'"
check "parallel_mapper left the database byte-identical" test "$before" = "$(sha "$work/ref.db")"
finish
