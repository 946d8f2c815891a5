# Helpers shared by the end-to-end test scripts (sourced, not run).
# Needs COLMAP and SURVEY_SIMULATOR in the environment (ctest sets them).
set -euo pipefail

: "${COLMAP:?set COLMAP to the built colmap binary}"
: "${SURVEY_SIMULATOR:?set SURVEY_SIMULATOR to the built survey_simulator}"

source "$(dirname "${BASH_SOURCE[0]}")/../tools/common.sh"

num_passed=0
num_failed=0

pass() { echo "PASS: $*"; num_passed=$((num_passed + 1)); }
fail() { echo "FAIL: $*"; num_failed=$((num_failed + 1)); }

# check NAME COMMAND...: the command's exit status decides.
check() {
  local name=$1; shift
  if "$@"; then pass "$name"; else fail "$name"; fi
}

# logged LOG CMD...: runs CMD with its output to LOG; if it fails, says so
# with its exit status and the end of LOG (which the test's EXIT trap would
# delete) and returns that status, which ends a test under set -e.
logged() {
  local log=$1 status=0
  shift
  "$@" >"$log" 2>&1 || status=$?
  if [[ $status -ne 0 ]]; then
    echo "FAILED (exit $status): ${*:1:3} ...; the end of its log:"
    tail -n 40 "$log" | sed 's/^/  | /'
  fi
  return "$status"
}

# check_centres MODEL TRUTH COUNT MAX_RMS: camera centres of MODEL within
# MAX_RMS metres RMS of the truth text model after a similarity alignment,
# over all COUNT images; the RMS is left in centres_rms.
check_centres() {
  local rms aligned
  read -r rms aligned <<<"$(center_rms "$COLMAP" "$1" "$2")"
  centres_rms=$rms  # for a caller that compares it with another model's
  check "camera centres within $4 m RMS of the truth after alignment ($rms m, $aligned of $3 images)" \
    python3 -c "import sys; sys.exit(0 if '$rms' != '-' and float('$rms') < $4 and $aligned == $3 else 1)"
}

# json_value FILE EXPR: the Python expression EXPR evaluated on the JSON
# document in FILE (bound to `d`), e.g. json_value summary.json 'len(d["clusters"])';
# booleans print as true/false; "-" if the file is missing or EXPR fails.
json_value() {
  python3 -c 'import json, sys
d = json.load(open(sys.argv[1]))
v = eval(sys.argv[2])
print(str(v).lower() if isinstance(v, bool) else v)' "$1" "$2" 2>/dev/null || echo -
}

# stage_value SUMMARY_JSON STAGE KEY: KEY of the matcher's stage STAGE
# ("first round", "matching", "expansion 1", ...), or "-" without it.
stage_value() {
  json_value "$1" "[x for x in d['stages'] if x['name'] == '$2'][0]['$3']"
}

# Prints the closing line ctest-independent runners read, and sets the exit code.
finish() {
  echo "$num_passed passed, $num_failed failed"
  [[ $num_failed -eq 0 ]]
}

# make_survey DIR STRIPS STATIONS SEED [SIMULATOR OPTIONS...]: renders a
# survey into DIR/survey (images/, truth/, truth_pairs.txt) and extracts SIFT
# features into DIR/db.db with the built colmap (CPU, one camera; at most
# $MAX_FEATURES per image, default COLMAP's 8192).
make_survey() {
  local dir=$1 strips=$2 stations=$3 seed=$4
  shift 4
  render_survey "$COLMAP" "$SURVEY_SIMULATOR" "$dir" "$dir/db.db" "${MAX_FEATURES:-8192}" \
    --strips "$strips" --stations_per_strip "$stations" --seed "$seed" "$@"
}

# verified_pairs DB [MIN_INLIERS]: pair ids with >= MIN_INLIERS (15)
# verified inliers, sorted.
verified_pairs() {
  sqlite3 "$1" "SELECT pair_id FROM two_view_geometries WHERE rows >= ${2:-15};" | LC_ALL=C sort
}

sha() { sha256sum "$1" | cut -d' ' -f1; }

# same_model A B: the two binary models are byte-identical (cameras, images,
# points).
same_model() {
  local f
  for f in cameras images points3D; do
    cmp -s "$1/$f.bin" "$2/$f.bin" || return 1
  done
}


# db_consistent DB: PRAGMA integrity_check is ok, every pair with matches has
# a two-view geometry and the other way round, and no pair is stored twice.
db_consistent() {
  local db=$1
  [[ "$(sqlite3 "$db" 'PRAGMA integrity_check;')" == ok ]] || return 1
  [[ "$(sqlite3 "$db" 'SELECT COUNT(*) FROM matches m LEFT JOIN two_view_geometries t
        USING(pair_id) WHERE t.pair_id IS NULL;')" == 0 ]] || return 1
  [[ "$(sqlite3 "$db" 'SELECT COUNT(*) FROM two_view_geometries t LEFT JOIN matches m
        USING(pair_id) WHERE m.pair_id IS NULL;')" == 0 ]] || return 1
  [[ "$(sqlite3 "$db" 'SELECT COUNT(*) - COUNT(DISTINCT pair_id) FROM matches;')" == 0 ]]
}

# matched_pairs DB: the pair ids that have matches, sorted.
matched_pairs() {
  sqlite3 "$1" "SELECT pair_id FROM matches;" | LC_ALL=C sort
}

# wait_until TENTHS CMD...: runs CMD every 0.1 s until it succeeds (true) or
# TENTHS tries have failed (false).
wait_until() {
  local tenths=$1
  shift
  for _ in $(seq "$tenths"); do
    "$@" && return 0
    sleep 0.1
  done
  return 1
}

# wait_for_line PATTERN LOG [TENTHS]: waits (up to TENTHS / 10 s, default
# 90 s) until LOG contains PATTERN; false if it never does.
wait_for_line() {
  wait_until "${3:-900}" grep -q -- "$1" "$2" 2>/dev/null
}

# progress_lines LOG REGEX: LOG's progress lines, those matching REGEX, whose
# groups 1 and 2 are "done" and "total" (Matching block \[(\d+)/(\d+)\]):
# true if they count 1..total in order, each says the time elapsed, and each
# but the last the time left ("about ... left"), as common/progress.h writes.
progress_lines() {
  python3 - "$1" "$2" <<'PY'
import re, sys
lines = [(m, l) for l in open(sys.argv[1]) for m in [re.search(sys.argv[2], l)] if m]
done = [int(m.group(1)) for m, _ in lines]
total = {int(m.group(2)) for m, _ in lines}
problems = []
if not lines or len(total) != 1 or done != list(range(1, max(total) + 1)):
    problems.append(f"counts {done} of {sorted(total)}")
for m, l in lines:
    left = int(m.group(1)) < int(m.group(2))
    if not re.search(r" elapsed" + (r", about [0-9.]+(s| min| h) left$" if left else r"$"),
                     l.rstrip("\n")):
        problems.append("line " + repr(l.strip()))
if problems:
    print("progress lines:", "; ".join(problems[:3]))
sys.exit(1 if problems else 0)
PY
}
