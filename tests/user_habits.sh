#!/usr/bin/env bash
# A user's habits with paths (issue 39): outputs pointed at inputs, folders
# where files go, missing or read-only folders, foreign files where a command
# writes, names the match list cannot hold. Each case asserts the message,
# that it names the option, the exit status, that no work started, and that
# every input -- the database, the images, the user's own files -- is
# byte-identical afterwards. Permissions are tried as an ordinary user
# (`nobody` when run as root).
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
chmod 755 "$work"
make_survey "$work" 2 5 5
images=$work/survey/images
cp "$work/db.db" "$work/matched.db"
logged "$work/match.log" "$COLMAP" vlad_hnsw_matcher --database_path "$work/matched.db"

# as_user CMD...: CMD as an ordinary user (root bypasses file permissions).
as_user() {
  if [[ $EUID -eq 0 ]]; then
    setpriv --reuid=65534 --regid=65534 --clear-groups -- "$@"
  else
    "$@"
  fi
}

# The binary the ordinary user runs: the build's, or a copy in $work when
# the build tree lies where that user cannot reach it (a CI clone under a
# private folder).
user_colmap=$COLMAP
if [[ $EUID -eq 0 ]] && ! as_user test -x "$COLMAP"; then
  cp "$COLMAP" "$work/colmap"
  chmod 755 "$work/colmap"
  user_colmap=$work/colmap
fi

# fingerprint PATH...: one hash over the contents, names and modes of every
# file and folder under PATH (missing paths count as such).
fingerprint() {
  local p
  for p in "$@"; do
    if [[ -e "$p" ]]; then
      find "$p" -printf '%P %m %y\n' | LC_ALL=C sort
      find "$p" -type f -print0 | LC_ALL=C sort -z | xargs -0 -r sha256sum
    else
      echo "missing $p"
    fi
  done | sha256sum | cut -d' ' -f1
}

# refused NAME TEXT "INPUTS..." COMMAND ARGS...: the command exits 1 with an
# ERROR that says TEXT, before any work (no retrieval, no mapping), and every
# path in INPUTS is as it was. Runs as_user when RUN_AS_USER=1.
refused() {
  local name=$1 text=$2 inputs=$3 status=0 before after
  shift 3
  read -r -a paths <<<"$inputs"
  before=$(fingerprint "${paths[@]}")
  if [[ "${RUN_AS_USER:-0}" == 1 ]]; then
    as_user "$user_colmap" "$@" >"$work/out.log" 2>&1 || status=$?
  else
    "$COLMAP" "$@" >"$work/out.log" 2>&1 || status=$?
  fi
  after=$(fingerprint "${paths[@]}")
  if [[ $status -ne 1 ]]; then
    fail "$name: exit status $status, not 1"; sed 's/^/  | /' "$work/out.log" | tail -5; return
  fi
  if ! grep -q "^ERROR: .*$text" "$work/out.log"; then
    fail "$name: no 'ERROR: ...$text' in:"; sed 's/^/  | /' "$work/out.log" | tail -5; return
  fi
  if grep -q "Check failed" "$work/out.log"; then
    fail "$name: a raw 'Check failed' in the output"; return
  fi
  if grep -qE "VLAD \+ HNSW match-pair retrieval|Partition|Cluster [0-9]+ mapped" "$work/out.log"; then
    fail "$name: the work started before the refusal"; return
  fi
  if [[ "$before" != "$after" ]]; then
    fail "$name: an input changed ($inputs)"; return
  fi
  pass "$name"
}

m=vlad_hnsw_matcher
p=--VladHnswMatching
db=$work/db.db
inputs="$db $images"
for side in "" -wal -shm; do
  refused "match list at the database$side" "match_list_path .* is the database" \
    "$inputs" $m --database_path "$db" $p.match_list_path "$db$side"
done
refused "summary at the database (retrieval only)" "summary_path .* is the database" \
  "$inputs" $m --database_path "$db" $p.retrieval_only 1 \
  $p.match_list_path "$work/pairs.txt" $p.summary_path "$db"
check "... and no match list was written" test ! -e "$work/pairs.txt"
check "... nor a -wal beside the database" test ! -e "$db-wal"
refused "codebook at the database" "codebook_path .* is the database" \
  "$inputs" $m --database_path "$db" $p.codebook_path "$db"
mkdir -p "$work/a_folder"
refused "codebook that is a folder" "codebook_path .* is a folder" \
  "$inputs $work/a_folder" $m --database_path "$db" $p.codebook_path "$work/a_folder"
refused "match list that is a folder" "match_list_path .* is a folder" \
  "$inputs $work/a_folder" $m --database_path "$db" $p.retrieval_only 1 \
  $p.match_list_path "$work/a_folder"
refused "summary in a missing folder" "summary_path .* which does not exist" \
  "$inputs" $m --database_path "$db" $p.summary_path "$work/missing/summary.json"
refused "codebook in a missing folder" "codebook_path .* which does not exist" \
  "$inputs" $m --database_path "$db" $p.codebook_path "$work/missing/words.codebook"
echo "the user's notes" >"$work/notes.txt"
refused "report folder that is a file" "report_path .* is a file, not a folder" \
  "$inputs $work/notes.txt" $m --database_path "$db" $p.report_path "$work/notes.txt"
refused "summary and match list at one path" "summary_path .* is also $p.match_list_path" \
  "$inputs" $m --database_path "$db" $p.match_list_path "$work/x.txt" \
  $p.summary_path "$work/x.txt"
mkdir -p "$work/their_report"
echo '{"theirs": true}' >"$work/their_report/summary.json"
refused "report folder with the user's own summary.json" "report_path .* which vlad_hnsw_matcher did not write" \
  "$inputs $work/their_report" $m --database_path "$db" $p.report_path "$work/their_report"
refused "database path that is a folder" "database_path .* is a folder" \
  "$inputs" $m --database_path "$work/a_folder"
refused "retrieval only without a match list" "retrieval_only 1 .* pass $p.match_list_path" \
  "$inputs" $m --database_path "$db" $p.retrieval_only 1
refused "retrieval only with a report" "report_path .*retrieval_only 1" \
  "$inputs" $m --database_path "$db" $p.retrieval_only 1 $p.match_list_path "$work/y.txt" \
  $p.report_path "$work/r"

# An existing codebook with another number of words than asked for.
logged "$work/cb.log" "$COLMAP" $m --database_path "$db" $p.retrieval_only 1 \
  $p.match_list_path "$work/cb.txt" $p.num_words 64 $p.codebook_path "$work/64.codebook"
refused "a codebook of 64 words when 256 are asked for" "has 64 words, but $p.num_words is 256" \
  "$inputs $work/64.codebook" $m --database_path "$db" $p.codebook_path "$work/64.codebook"
echo "not a codebook" >"$work/words.txt"
refused "a codebook path holding another file" "not a colmap_ext codebook file .* pass another" \
  "$inputs $work/words.txt" $m --database_path "$db" $p.codebook_path "$work/words.txt"
check "... which the message does not tell to delete" bash -c "! grep -q delete '$work/out.log'"

# Names the match list cannot hold (matches_importer splits at spaces).
cp "$db" "$work/spaces.db"
sqlite3 "$work/spaces.db" "UPDATE images SET name = 'flight 1/' || name WHERE image_id <= 3;"
refused "image names with spaces and a match list" "3 image name.* 'flight 1/.*match_list_path" \
  "$work/spaces.db" $m --database_path "$work/spaces.db" $p.match_list_path "$work/sp.txt"

# Two images with GPS: no spacing to measure, so VLAD alone, said so.
cp "$db" "$work/two.db"
sqlite3 "$work/two.db" "DELETE FROM images WHERE image_id > 2; DELETE FROM keypoints WHERE image_id > 2;
                        DELETE FROM descriptors WHERE image_id > 2;"
"$COLMAP" $m --database_path "$work/two.db" $p.topup_min_partners 0 >"$work/two.log" 2>&1 || true
check "two images with priors: the matcher says the priors cannot gate them" \
  grep -q "fewer than 3 distinct positions" "$work/two.log"
check "... and matches their pair" \
  test "$(sqlite3 "$work/two.db" 'SELECT COUNT(*) FROM matches;')" -eq 1
refused "two images with priors and use_priors on" "fewer than 3 distinct positions" \
  "$work/two.db" $m --database_path "$work/two.db" $p.use_priors on

# Permissions, as an ordinary user.
mkdir -p "$work/user"
cp "$db" "$work/user/ro.db"
chmod 444 "$work/user/ro.db"
chown -R 65534:65534 "$work/user" 2>/dev/null || true
RUN_AS_USER=1 refused "a read-only database" "database .*ro.db is read-only" \
  "$work/user" $m --database_path "$work/user/ro.db"
check "... leaves no -wal or -shm beside it" \
  bash -c "! ls '$work/user' | grep -q -- '-wal\|-shm'"
mkdir -p "$work/user/locked"
cp "$db" "$work/user/locked/db.db"
chown -R 65534:65534 "$work/user/locked" 2>/dev/null || true
chmod 555 "$work/user/locked"
RUN_AS_USER=1 refused "a database in a read-only folder" "folder .*locked of database .* is read-only" \
  "$work/user/locked" $m --database_path "$work/user/locked/db.db"
RUN_AS_USER=1 refused "a summary in a read-only folder" "summary_path .* cannot be written" \
  "$work/user" $m --database_path "$work/user/ro.db" $p.retrieval_only 1 \
  $p.match_list_path "$work/user/pairs.txt" $p.summary_path "$work/user/locked/s.json"
status=0
as_user "$user_colmap" $m --database_path "$work/user/ro.db" $p.retrieval_only 1 \
  $p.match_list_path "$work/user/ro_pairs.txt" >"$work/ro.log" 2>&1 || status=$?
check "retrieval only reads a read-only database" test "$status" -eq 0 -a -s "$work/user/ro_pairs.txt"
chmod 755 "$work/user/locked"

# parallel_mapper.
pm() { "$COLMAP" parallel_mapper --database_path "$work/matched.db" --image_path "$images" "$@"; }
mdb=$work/matched.db
minputs="$mdb $images"
mkdir -p "$work/mine/sub"
echo "the user's" >"$work/mine/keep.txt"
echo "the user's" >"$work/mine/sub/keep.txt"
for overwrite in 0 1; do
  refused "workspace at the user's folder (overwrite $overwrite)" \
    "workspace_path .*keep.txt, which parallel_mapper did not write" \
    "$minputs $work/mine" parallel_mapper --database_path "$mdb" --image_path "$images" \
    --output_path "$work/sparse" --ParallelMapping.workspace_path "$work/mine" \
    --overwrite $overwrite
  check "... without suggesting --overwrite" bash -c "! grep -q 'pass --overwrite' '$work/out.log'"
  refused "workspace at a file (overwrite $overwrite)" "workspace_path .* is a file" \
    "$minputs $work/notes.txt" parallel_mapper --database_path "$mdb" --image_path "$images" \
    --output_path "$work/sparse" --ParallelMapping.workspace_path "$work/notes.txt" \
    --overwrite $overwrite
  refused "workspace at the database's folder (overwrite $overwrite)" \
    "workspace_path .* holds the database" \
    "$minputs $work/notes.txt" parallel_mapper --database_path "$mdb" --image_path "$images" \
    --output_path "$work/sparse" --ParallelMapping.workspace_path "$work" \
    --overwrite $overwrite
  mkdir -p "$work/out_$overwrite/workspace"
  echo "the user's" >"$work/out_$overwrite/workspace/plan.txt"
  refused "the user's own workspace/ in output_path (overwrite $overwrite)" \
    "workspace_path .*plan.txt, which parallel_mapper did not write" \
    "$minputs $work/out_$overwrite" parallel_mapper --database_path "$mdb" --image_path "$images" \
    --output_path "$work/out_$overwrite" --overwrite $overwrite
done
refused "output inside the image folder" "output_path .* inside the image folder" \
  "$minputs" parallel_mapper --database_path "$mdb" --image_path "$images" \
  --output_path "$images/sparse"
refused "output at the database" "output_path .* is the database" \
  "$minputs" parallel_mapper --database_path "$mdb" --image_path "$images" --output_path "$mdb"
refused "workspace at output_path" "workspace_path .* is also --output_path" \
  "$minputs" parallel_mapper --database_path "$mdb" --image_path "$images" \
  --output_path "$work/sp2" --ParallelMapping.workspace_path "$work/sp2"
mkdir -p "$work/models/0"
for f in cameras images points3D; do echo x >"$work/models/0/$f.bin"; done
echo "the user's dense notes" >"$work/models/0/notes.txt"
refused "a model folder holding the user's file (overwrite 1)" "0, which is not a COLMAP model" \
  "$minputs $work/models" parallel_mapper --database_path "$mdb" --image_path "$images" \
  --output_path "$work/models" --overwrite 1
mkdir -p "$work/their_report2"
echo "<html>mine</html>" >"$work/their_report2/report.html"
refused "report folder with the user's report.html" "report_path .* which parallel_mapper did not write" \
  "$minputs $work/their_report2" parallel_mapper --database_path "$mdb" --image_path "$images" \
  --output_path "$work/sp3" --ParallelMapping.report_path "$work/their_report2"
refused "mapper: database path that is a folder" "database_path .* is a folder" \
  "$minputs" parallel_mapper --database_path "$work/a_folder" --image_path "$images" \
  --output_path "$work/sp4"
refused "mapper: an empty output path" "needs --output_path" \
  "$minputs" parallel_mapper --database_path "$mdb" --image_path "$images" --output_path ""

# A read-only matched database maps (parallel_mapper only reads it).
mkdir -p "$work/user/map"
cp "$mdb" "$work/user/map/ro.db"
chmod 444 "$work/user/map/ro.db"
chown -R 65534:65534 "$work/user/map" 2>/dev/null || true
before=$(fingerprint "$work/user/map/ro.db" "$images")
status=0
as_user "$user_colmap" parallel_mapper --database_path "$work/user/map/ro.db" --image_path "$images" \
  --output_path "$work/user/map/sparse" >"$work/ro_map.log" 2>&1 || status=$?
check "parallel_mapper maps a read-only database as a user" \
  test "$status" -eq 0 -a -e "$work/user/map/sparse/0/images.bin"
check "... which stays as it was" test "$before" = "$(fingerprint "$work/user/map/ro.db" "$images")"

finish
