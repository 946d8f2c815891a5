#!/usr/bin/env bash
# Bad input to vlad_hnsw_matcher: a clear message, a non-zero exit and the
# database byte-identical; the codebook and retrieval-only paths; Ctrl-C.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
make_survey "$work" 2 5 5
db=$work/db.db

# expect_error NAME TEXT DB_OR_EMPTY ARGS...: the command fails, says TEXT,
# and leaves DB (if given) byte-identical.
expect_error() {
  local name=$1 text=$2 target=$3; shift 3
  local before="" status=0
  [[ -n "$target" && -f "$target" ]] && before=$(sha "$target")
  "$COLMAP" vlad_hnsw_matcher "$@" >"$work/out.log" 2>&1 || status=$?
  if [[ $status -eq 0 ]]; then
    fail "$name: exit status 0"; return
  fi
  if ! grep -q -- "$text" "$work/out.log"; then
    fail "$name: no '$text' in output:"; cat "$work/out.log"; return
  fi
  if [[ -n "$before" && "$before" != "$(sha "$target")" ]]; then
    fail "$name: $target changed"; return
  fi
  pass "$name (exit $status)"
}

expect_error "missing database" "does not exist" "" \
  --database_path "$work/missing.db"
check "missing database is not created" test ! -e "$work/missing.db"

echo "just some text, not a database at all, long enough for a header" >"$work/text.db"
expect_error "text file as database" "not an SQLite database" "$work/text.db" \
  --database_path "$work/text.db"

sqlite3 "$work/foreign.db" "CREATE TABLE survey(x INTEGER); INSERT INTO survey VALUES (1);"
expect_error "foreign SQLite database" "is not a COLMAP database" "$work/foreign.db" \
  --database_path "$work/foreign.db"

"$COLMAP" database_creator --database_path "$work/empty.db" >/dev/null 2>&1
expect_error "database without images" "0 image(s) with descriptors" "$work/empty.db" \
  --database_path "$work/empty.db"

cp "$db" "$work/nodesc.db"
sqlite3 "$work/nodesc.db" "DELETE FROM descriptors;"
expect_error "images without descriptors" "0 image(s) with descriptors" "$work/nodesc.db" \
  --database_path "$work/nodesc.db"

cp "$db" "$work/somedesc.db"
sqlite3 "$work/somedesc.db" "DELETE FROM descriptors WHERE image_id = 1;"
before=$(sha "$work/somedesc.db")
"$COLMAP" vlad_hnsw_matcher --database_path "$work/somedesc.db" \
  --VladHnswMatching.retrieval_only 1 \
  --VladHnswMatching.match_list_path "$work/some.txt" >"$work/out.log" 2>&1
check "an image without descriptors is skipped with a warning" \
  grep -q "1 image(s) have no descriptors" "$work/out.log"
check "retrieval-only leaves the database byte-identical" \
  test "$before" = "$(sha "$work/somedesc.db")"
check "retrieval-only writes the match list" test -s "$work/some.txt"

expect_error "fewer training descriptors than words" "at least as many descriptors as words" "$db" \
  --database_path "$db" --VladHnswMatching.num_words 100000
expect_error "fraction out of range" "codebook_image_fraction" "$db" \
  --database_path "$db" --VladHnswMatching.codebook_image_fraction 1.5
expect_error "unknown index type" "index_type 'ivf' is not one of: auto, hnsw, exact" "$db" \
  --database_path "$db" --VladHnswMatching.index_type ivf
expect_error "unknown use_priors mode" "use_priors 'yes' is not one of: auto, on, off" "$db" \
  --database_path "$db" --VladHnswMatching.use_priors yes
# GPS priors removed: use_priors on is refused, auto falls back to VLAD alone.
cp "$db" "$work/nogps.db"
sqlite3 "$work/nogps.db" "UPDATE images SET prior_tx = NULL, prior_ty = NULL, prior_tz = NULL;"
expect_error "use_priors on without any prior" "use_priors on, but 0 of" "$work/nogps.db" \
  --database_path "$work/nogps.db" --VladHnswMatching.use_priors on \
  --VladHnswMatching.retrieval_only 1 --VladHnswMatching.match_list_path "$work/nogps.txt"
check "use_priors auto without priors: VLAD alone, said so" \
  bash -c "'$COLMAP' vlad_hnsw_matcher --database_path '$work/nogps.db' --VladHnswMatching.retrieval_only 1 \
             --VladHnswMatching.match_list_path '$work/nogps.txt' 2>&1 | grep -q 'pairs from VLAD alone'"
expect_error "ef_search below the neighbours asked" "hnsw_ef_search" "$db" \
  --database_path "$db" --VladHnswMatching.hnsw_ef_search 10
expect_error "retrieval-only without a match list" "retrieval_only" "$db" \
  --database_path "$db" --VladHnswMatching.retrieval_only 1
expect_error "not a number" "Failed to parse options" "$db" \
  --database_path "$db" --VladHnswMatching.num_words many

echo "garbage" >"$work/garbage.codebook"
expect_error "codebook of the wrong format" "is not a colmap_ext codebook" "$db" \
  --database_path "$db" --VladHnswMatching.codebook_path "$work/garbage.codebook"
python3 - "$work/dim64.codebook" <<'PY'
import struct, sys
with open(sys.argv[1], "wb") as f:
    f.write(b"COLMAP_EXT_CODEBOOK\0" + struct.pack("<Iii", 1, 4, 64))
    f.write(struct.pack("<256f", *([0.5] * 256)))
PY
expect_error "codebook of the wrong dimension" "dimension 64" "$db" \
  --database_path "$db" --VladHnswMatching.codebook_path "$work/dim64.codebook"
python3 - "$work/v9.codebook" <<'PY'
import struct, sys
with open(sys.argv[1], "wb") as f:
    f.write(b"COLMAP_EXT_CODEBOOK\0" + struct.pack("<Iii", 9, 4, 128))
PY
expect_error "codebook of a newer format version" "format version 9" "$db" \
  --database_path "$db" --VladHnswMatching.codebook_path "$work/v9.codebook"

# Codebook: trained and written once, read by the next run.
"$COLMAP" vlad_hnsw_matcher --database_path "$db" --VladHnswMatching.retrieval_only 1 \
  --VladHnswMatching.match_list_path "$work/a.txt" \
  --VladHnswMatching.codebook_path "$work/survey.codebook" >"$work/out.log" 2>&1
check "codebook written" grep -q "Codebook: written to" "$work/out.log"
"$COLMAP" vlad_hnsw_matcher --database_path "$db" --VladHnswMatching.retrieval_only 1 \
  --VladHnswMatching.match_list_path "$work/b.txt" \
  --VladHnswMatching.codebook_path "$work/survey.codebook" >"$work/out.log" 2>&1
check "codebook read back" grep -q "Codebook: read 256 words" "$work/out.log"
check "same codebook, same pairs" cmp -s "$work/a.txt" "$work/b.txt"

# interrupt_when PATTERN DB LOG ARGS...: runs vlad_hnsw_matcher ARGS on DB
# and sends Ctrl-C once LOG shows PATTERN; checks exit 130, the message, and
# a consistent database that keeps the committed blocks.
interrupt_when() {
  local pattern=$1 target=$2 log=$3; shift 3
  local pid status=0
  "$COLMAP" vlad_hnsw_matcher --database_path "$target" "$@" >"$log" 2>&1 &
  pid=$!
  wait_for_line "$pattern" "$log" || true
  kill -INT "$pid" 2>/dev/null || echo "(the matcher ended before the Ctrl-C)"
  wait "$pid" || status=$?
  check "interrupted at '$pattern': exits 130" test "$status" -eq 130
  check "interrupted at '$pattern': says the matched pairs are kept" \
    grep -q "pairs matched in this run are committed" "$log"
  check "interrupted at '$pattern': database consistent" db_consistent "$target"
}

# Ctrl-C while matching: the blocks finished so far stay; a rerun continues.
cp "$db" "$work/int.db"
# (Every pair of the 10 images: 45, in 9 blocks; the GPS priors would gate
# some away, the pretest fail some.)
match_args=(--VladHnswMatching.selection fixed --VladHnswMatching.fixed_num_neighbors 9
            --VladHnswMatching.use_priors off --VladHnswMatching.pretest_retrieved 0
            --VladHnswMatching.block_size 5 --SiftMatching.num_threads 1)
interrupt_when "Matching block \[2/" "$work/int.db" "$work/int.log" "${match_args[@]}"
kept=$(sqlite3 "$work/int.db" 'SELECT COUNT(*) FROM matches;')
check "the interrupted run kept its finished blocks ($kept pairs)" test "$kept" -ge 5
check "... and did not finish (45 pairs)" test "$kept" -lt 45
"$COLMAP" vlad_hnsw_matcher --database_path "$work/int.db" "${match_args[@]}" >"$work/rerun.log" 2>&1
check "the rerun skips what was kept" grep -q "^Matching: 45 pairs, $kept already matched" "$work/rerun.log"
check "the rerun completes the pairs" test "$(sqlite3 "$work/int.db" 'SELECT COUNT(*) FROM matches;')" -eq 45

# Ctrl-C in the pretest of the retrieved pairs (slowed: all but one feature
# of the smallest image pretested, one thread): nothing is written.
cp "$db" "$work/int3.db"
before=$(sha "$work/int3.db")
min_features=$(sqlite3 "$work/int3.db" 'SELECT MIN(rows) FROM keypoints;')
interrupt_when "Matching and verifying the retrieved pairs" "$work/int3.db" "$work/int3.log" \
  --VladHnswMatching.selection fixed --VladHnswMatching.fixed_num_neighbors 9 \
  --VladHnswMatching.use_priors off --SiftMatching.num_threads 1 \
  --VladHnswMatching.pretest_num_features $((min_features - 1))
check "... it says the pretest was interrupted" \
  grep -q "^Pretest of the retrieved pairs: interrupted after" "$work/int3.log"
check "... and the database is as it was" test "$before" = "$(sha "$work/int3.db")"

# Ctrl-C in a match-graph expansion round: the retrieved pairs stay matched.
# (The paper's selection: with the priors' floor every pair of the 10 images
# is retrieved and no expansion is left to interrupt.)
cp "$db" "$work/int2.db"
interrupt_when "Match-graph expansion \[1/3\]" "$work/int2.db" "$work/int2.log" \
  --VladHnswMatching.use_priors off \
  --SiftMatching.num_threads 1 --VladHnswMatching.expansion_rounds 3 \
  --VladHnswMatching.block_size 5
retrieved=$(grep -oP '^Matching: \K[0-9]+' "$work/int2.log" || echo 0)
check "the retrieved pairs ($retrieved) stay matched" \
  test "$(sqlite3 "$work/int2.db" 'SELECT COUNT(*) FROM matches;')" -ge "$retrieved"

finish
