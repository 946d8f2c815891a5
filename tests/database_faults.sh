#!/usr/bin/env bash
# The database or the output in trouble: locked by another process (at the
# start and in the middle of matching), on a read-only file system, on a
# full disk. Each gives a clear message, exit status 1 and a consistent
# database; a rerun where the trouble is gone continues. Needs root (mounts
# small tmpfs file systems, unmounted on exit).
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
mounts=()
holders=()
cleanup() {
  for p in "${holders[@]}"; do kill "$p" 2>/dev/null || true; done
  for m in "${mounts[@]}"; do umount "$m" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
make_survey "$work" 2 5 5
db=$work/db.db
# Every pair of the 10 images: 45, in 9 blocks (priors off: the GPS gate
# would keep fewer).
match_args=(--VladHnswMatching.selection fixed --VladHnswMatching.fixed_num_neighbors 9
            --VladHnswMatching.use_priors off
            --VladHnswMatching.block_size 5 --SiftMatching.num_threads 1)

# run_expecting NAME TEXT COMMAND ARGS...: exit status 1 and TEXT in the output.
run_expecting() {
  local name=$1 text=$2; shift 2
  local status=0
  "$COLMAP" "$@" >"$work/out.log" 2>&1 || status=$?
  check "$name: exit status 1 (got $status)" test "$status" -eq 1
  if grep -q -- "$text" "$work/out.log"; then pass "$name: says '$text'"
  else fail "$name: no '$text' in:"; cat "$work/out.log"; fi
}

# hold_lock DB SQL SECONDS: another process that runs SQL and keeps its lock
# for SECONDS (waiting up to 30 s to get it); returns once the lock is held.
hold_lock() {
  local flag=$work/held.$RANDOM
  python3 -c "
import sqlite3, sys, time
con = sqlite3.connect(sys.argv[1], timeout=30, isolation_level=None)
con.executescript(sys.argv[2])
open(sys.argv[3], 'w').close()
time.sleep(float(sys.argv[4]))" "$1" "$2" "$flag" "$3" &
  holders+=($!)
  wait_until 300 test -e "$flag"
}

# tmpfs_at DIR SIZE [ro]: a fresh tmpfs of SIZE mounted at DIR.
tmpfs_at() {
  mkdir -p "$1"
  mount -t tmpfs -o "size=$2" tmpfs "$1"
  mounts+=("$1")
}

section() { echo "== [${SECONDS} s] $*"; }

section "locked at the start"
## Locked at the start: a bounded wait, then a message; the file unchanged.
cp "$db" "$work/locked.db"
before=$(sha "$work/locked.db")
hold_lock "$work/locked.db" "BEGIN EXCLUSIVE; CREATE TABLE IF NOT EXISTS cameras(x);" 60
start=$(date +%s)
run_expecting "matcher on a locked database" "is locked by another process" \
  vlad_hnsw_matcher --database_path "$work/locked.db" --VladHnswMatching.lock_timeout 2
waited=$(( $(date +%s) - start ))
check "it waited about the lock timeout (${waited} s)" test "$waited" -ge 2 -a "$waited" -le 15
kill "${holders[-1]}"; wait "${holders[-1]}" 2>/dev/null || true
check "the locked database is byte-identical" test "$before" = "$(sha "$work/locked.db")"

section "reader under a lock"
# A reader (parallel_mapper) meets a writer's lock only outside WAL mode.
cp "$db" "$work/rollback.db"
sqlite3 "$work/rollback.db" "PRAGMA journal_mode=DELETE;" >/dev/null
hold_lock "$work/rollback.db" "BEGIN EXCLUSIVE; DELETE FROM matches;" 60
run_expecting "parallel_mapper on a locked database" "is locked by another process" \
  parallel_mapper --database_path "$work/rollback.db" --image_path "$work/survey/images" \
  --output_path "$work/locked_sparse" --ParallelMapping.lock_timeout 1
kill "${holders[-1]}"; wait "${holders[-1]}" 2>/dev/null || true

section "locked mid-run"
## Locked in the middle of matching: COLMAP's statement fails after the
## timeout; the blocks committed before stay, and a rerun continues.
cp "$db" "$work/midlock.db"
"$COLMAP" vlad_hnsw_matcher --database_path "$work/midlock.db" "${match_args[@]}" \
  --VladHnswMatching.lock_timeout 2 >"$work/midlock.log" 2>&1 &
pid=$!
wait_for_line "Matching block \[2/" "$work/midlock.log"
hold_lock "$work/midlock.db" "BEGIN EXCLUSIVE;" 20
status=0; wait "$pid" || status=$?
kill "${holders[-1]}"; wait "${holders[-1]}" 2>/dev/null || true
check "matcher locked out mid-run: exit status 1 (got $status)" test "$status" -eq 1
check "matcher locked out mid-run: says what to do" grep -q "every block committed before it is kept" "$work/midlock.log"
check "matcher locked out mid-run: database consistent" db_consistent "$work/midlock.db"
kept=$(sqlite3 "$work/midlock.db" 'SELECT COUNT(*) FROM matches;')
check "matcher locked out mid-run: finished blocks kept ($kept pairs)" test "$kept" -ge 5
"$COLMAP" vlad_hnsw_matcher --database_path "$work/midlock.db" "${match_args[@]}" >"$work/out.log" 2>&1
check "the rerun completes (45 pairs)" test "$(sqlite3 "$work/midlock.db" 'SELECT COUNT(*) FROM matches;')" -eq 45

section "read-only"
## A read-only file system.
tmpfs_at "$work/ro" 64m
cp "$db" "$work/ro/db.db"
mount -o remount,ro "$work/ro"
before=$(sha "$work/ro/db.db")
run_expecting "matcher on a read-only database" "read-only" \
  vlad_hnsw_matcher --database_path "$work/ro/db.db"
run_expecting "retrieval-only on a read-only folder" "Copy the database to a writable folder" \
  vlad_hnsw_matcher --database_path "$work/ro/db.db" --VladHnswMatching.retrieval_only 1 \
  --VladHnswMatching.match_list_path "$work/ro_pairs.txt"
run_expecting "parallel_mapper output on a read-only folder" "$work/ro/sparse" \
  parallel_mapper --database_path "$work/midlock.db" --image_path "$work/survey/images" \
  --output_path "$work/ro/sparse"
check "the read-only database is byte-identical" test "$before" = "$(sha "$work/ro/db.db")"

section "full disk, matcher"
## A full disk under the database while matching.
size=$(( $(stat -c %s "$db") + 96 * 1024 ))
tmpfs_at "$work/full" "$size"
cp "$db" "$work/full/db.db"
run_expecting "matcher on a full disk" "disk is full" \
  vlad_hnsw_matcher --database_path "$work/full/db.db" "${match_args[@]}"
check "full disk: database consistent" db_consistent "$work/full/db.db"
kept=$(sqlite3 "$work/full/db.db" 'SELECT COUNT(*) FROM matches;')
cp "$work/full/db.db" "$work/after_full.db"
[[ -f "$work/full/db.db-wal" ]] && cp "$work/full/db.db-wal" "$work/after_full.db-wal"
"$COLMAP" vlad_hnsw_matcher --database_path "$work/after_full.db" "${match_args[@]}" >"$work/out.log" 2>&1
check "with space again the rerun continues from $kept pairs to 45" \
  test "$(sqlite3 "$work/after_full.db" 'SELECT COUNT(*) FROM matches;')" -eq 45

section "full disk, parallel_mapper"
## A full disk under parallel_mapper's output: no partial model appears, and
## an existing model is left as it was.
"$COLMAP" vlad_hnsw_matcher --database_path "$db" "${match_args[@]}" >"$work/out.log" 2>&1
tmpfs_at "$work/small" 48k
mkdir -p "$work/small/sparse/0"
echo "an old model" >"$work/small/sparse/0/cameras.txt"
run_expecting "parallel_mapper on a full disk" "disk full" \
  parallel_mapper --database_path "$db" --image_path "$work/survey/images" \
  --output_path "$work/small/sparse" --overwrite 1 \
  --ParallelMapping.max_cluster_size 6 --ParallelMapping.image_overlap 4
check "full disk: the old model is untouched" grep -q "an old model" "$work/small/sparse/0/cameras.txt"
check "full disk: no staging folder left" test ! -e "$work/small/sparse/.colmap_ext-staging"
check "full disk: no other model folder" \
  test "$(find "$work/small/sparse" -maxdepth 1 -regextype posix-extended -regex '.*/[0-9]+' | wc -l)" -eq 1
check "full disk: the cluster that could not be kept is a warning" \
  grep -q "could not be kept in the workspace" "$work/out.log"

section "done"
finish
