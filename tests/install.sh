#!/usr/bin/env bash
# `cmake --install build --prefix DIR` (issue 41): colmap with our commands,
# the report tool where the binary finds it (relative to itself), and the
# docs. The installed tree is moved elsewhere before it runs, so it can only
# work from what it installed; both commands make their reports from it.
source "$(dirname "$0")/lib.sh"
: "${BUILD_DIR:?set BUILD_DIR to the build tree (ctest sets it)}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

logged "$work/install.log" cmake --install "$BUILD_DIR" --prefix "$work/prefix"
check "installs colmap" test -x "$work/prefix/bin/colmap"
check "installs the report tool" test -f "$work/prefix/share/colmap_ext/quality_report.py"
check "installs the README and the docs" \
  test -f "$work/prefix/share/doc/colmap_ext/README.md" -a -f "$work/prefix/share/doc/colmap_ext/reliability.md"
mv "$work/prefix" "$work/moved"
installed=$work/moved/bin/colmap
check "the installed colmap has our commands" bash -c "'$installed' help 2>&1 | grep -q vlad_hnsw_matcher"

make_survey "$work" 2 4 3
cp "$work/db.db" "$work/bare.db"
logged "$work/vlad.log" "$installed" vlad_hnsw_matcher --database_path "$work/db.db" \
  --VladHnswMatching.report_path "$work/matcher_report"
check "the installed matcher writes its report" test -s "$work/matcher_report/report.html"
check "... without a warning about it" \
  bash -c "! grep -q 'WARNING: no quality report\|WARNING: the quality report' '$work/vlad.log'"
logged "$work/pm.log" "$installed" parallel_mapper --database_path "$work/db.db" \
  --image_path "$work/survey/images" --output_path "$work/sparse"
check "the installed parallel_mapper writes its report" test -s "$work/sparse/report.html"
check "... without a warning" bash -c "! grep -q 'WARNING: the quality report' '$work/pm.log'"

# Without its report tool, the installed copy says where it looked (its own
# prefix, not the build or source tree) and keeps the matches.
rm "$work/moved/share/colmap_ext/quality_report.py"
status=0
"$installed" vlad_hnsw_matcher --database_path "$work/bare.db" \
  --VladHnswMatching.report_path "$work/report2" >"$work/bare.log" 2>&1 || status=$?
check "without the tool: the matcher still succeeds" test "$status" -eq 0
check "... and the warning names the prefix's tool" \
  grep -q "WARNING: the quality report could not be written.*$work/moved/share/colmap_ext/quality_report.py" "$work/bare.log"
check "... the matches are there" test "$(sqlite3 "$work/bare.db" 'SELECT COUNT(*) FROM matches;')" -gt 0

finish
