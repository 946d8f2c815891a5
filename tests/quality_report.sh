#!/usr/bin/env bash
# The quality reports, as a user gets them: vlad_hnsw_matcher
# --VladHnswMatching.report_path and parallel_mapper's default report on a
# generated survey with GPS priors, and tools/quality_report.py on a stock
# mapper model. Their figures equal the logs and model_analyzer; the pages
# render in headless Chromium (skipped with a message where it is missing);
# the same inputs give the same bytes.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
tool="python3 $(dirname "$0")/../tools/quality_report.py"

MAX_FEATURES=3000 make_survey "$work" 3 8 6 --gps_noise 2
num_images=$(sqlite3 "$work/db.db" "SELECT COUNT(*) FROM images;")

"$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db" \
  --VladHnswMatching.report_path "$work/matcher_report" >"$work/vlad.log" 2>&1
mreport=$work/matcher_report
check "the matcher wrote report.html and summary.json" \
  test -s "$mreport/report.html" -a -s "$mreport/summary.json"
logged=$(grep -oP '^Matching: .* \K[0-9]+(?= verified)' "$work/vlad.log" || echo -)
check "matcher summary: verified pairs as logged ($logged)" \
  test "$(stage_value "$mreport/summary.json" matching verified)" = "$logged"
check "matcher summary: a similarity curve per sampled image, with its cut" \
  test "$(json_value "$mreport/summary.json" 'len(d["retrieval"]["similarity_curves"]) == 4 and all(c["cut"] > 0 and len(c["scores"]) > 0 for c in d["retrieval"]["similarity_curves"])')" = true
veto=$(grep -oP '^Priors: .*beyond \K[0-9]+(?= local spacings vetoed)' "$work/vlad.log" || echo -)
spacing=$(grep -oP '^Priors: .*median spacing \K[0-9.]+(?= m)' "$work/vlad.log" || echo -)
check "matcher report: the priors' veto as logged ($veto spacings, median spacing $spacing m)" \
  grep -q "images gated</td><td>$veto</td><td>$spacing</td></tr>" "$mreport/report.html"
descriptors=$(grep -oP '^Global descriptors: \K[0-9]+-D VLADs, [a-z]+(?= search)' "$work/vlad.log" || echo -)
check "matcher report: the global descriptors and the search as logged ($descriptors)" \
  grep -q "<td>${descriptors%%,*}</td><td>${descriptors##*, }</td>" "$mreport/report.html"
expanded=$(grep -oP '^Expansion 1: \K[0-9]+(?= pairs)' "$work/vlad.log" || echo -)
check "matcher report: the expansion rounds as logged ($expanded pairs in the first, no pretest)" \
  grep -q "<td>expansion 1</td><td>-</td><td>$expanded</td>" "$mreport/report.html"
pretest=$(grep -oP '^Pretest of the retrieved pairs: \K[0-9]+ of [0-9]+' "$work/vlad.log" || echo -)
check "matcher report: the retrieved pairs' pretest as logged ($pretest pass)" \
  grep -q "<td>matching</td><td>${pretest/ of / / }</td>" "$mreport/report.html"

# The run's options as a project.ini beside the report (COLMAP's sections
# and ours), which runs the same again: nothing left to match.
check "the matcher wrote its options into project.ini, marked as its own" \
  bash -c "head -1 '$mreport/project.ini' | grep -q '^# written by colmap vlad_hnsw_matcher:'"
check "... with its own section ([VladHnswMatching], expansion_rounds=2) and COLMAP's" \
  bash -c "grep -q '^\[VladHnswMatching\]' '$mreport/project.ini' && grep -q '^expansion_rounds=2' '$mreport/project.ini' && grep -q '^\[SiftMatching\]' '$mreport/project.ini'"
logged "$work/again.log" "$COLMAP" vlad_hnsw_matcher --project_path "$mreport/project.ini"
check "--project_path project.ini runs it again: every pair already matched" \
  grep -qE "^Matching: [0-9]+ pairs, [0-9]+ already matched and skipped, 0 matched now" "$work/again.log"
mkdir -p "$work/foreign"
echo "[Mapper]" >"$work/foreign/project.ini"
status=0
"$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db" \
  --VladHnswMatching.report_path "$work/foreign" >"$work/foreign.log" 2>&1 || status=$?
check "a project.ini of the user's in report_path is refused, exit 1, and kept" \
  test "$status" -eq 1 -a "$(cat "$work/foreign/project.ini")" = "[Mapper]"
check "... the message names it" grep -q "project.ini, which vlad_hnsw_matcher did not write" "$work/foreign.log"

"$COLMAP" parallel_mapper --database_path "$work/db.db" --image_path "$work/survey/images" \
  --output_path "$work/sparse" --ParallelMapping.max_cluster_size 8 \
  --ParallelMapping.image_overlap 3 >"$work/pm.log" 2>&1
summary=$work/sparse/summary.json
check "the mapper wrote report.html beside summary.json" test -s "$work/sparse/report.html"
check "mapper summary: every image of the clusters named, overlap images too" \
  test "$(json_value "$summary" 'sum(len(c["core_images"]) for c in d["clusters"]) == d["images"] and any(c["overlap_images"] for c in d["clusters"])')" = true
"$COLMAP" model_analyzer --path "$work/sparse/0" >"$work/analyzer.log" 2>&1
registered=$(grep -oP 'Registered images: \K[0-9]+' "$work/analyzer.log" || echo 0)
points=$(grep -oP '^Points: \K[0-9]+' "$work/analyzer.log" || echo 0)
error=$(grep -oP 'Mean reprojection error: \K[0-9.]+' "$work/analyzer.log" || echo 0)
check "mapper summary = model_analyzer: $registered registered, $points points, $error px" \
  test "$(json_value "$summary" '(d["models"][0]["registered"], d["models"][0]["points"], round(d["models"][0]["mean_reprojection_error"], 4))')" = \
       "($registered, $points, $(python3 -c "print(round($error, 4))"))"

# What each page shows, from the same figures.
page=$work/sparse/report.html
check "mapper page: the model figures of model_analyzer" \
  grep -q "<td>$registered</td><td>$num_images</td><td>$points</td>" "$page"
check "mapper page: the merges and the final refinement, its schedule (COLMAP's for a survey this small) and how far it moved the cameras" \
  python3 -c "import sys; t = open('$page').read(); sys.exit(not ('<h2>Merges</h2>' in t and '<h2>Final refinement</h2>' in t and 'converged' in t and 'all points, squared' in t and 'camera centres moved' in t))"
check "mapper summary: each cluster's reprojection error, the refinement's camera shift" \
  test "$(json_value "$summary" 'all(0 < c["mean_reprojection_error"] < 2 for c in d["clusters"]) and d["models"][0]["final_refinement"]["camera_shift_max"] >= d["models"][0]["final_refinement"]["camera_shift_rms"] > 0')" = true
check "mapper page: the camera-centre difference to the GPS priors" grep -q "images with priors; RMS difference" "$page"
check "mapper page: the georeference, its origin, the offsets to the priors with no alignment" \
  bash -c "grep -q '<h2>Georeference</h2>' '$page' && grep -q 'east-north-up metres about latitude' '$page' && \
           grep -q 'camera centre minus its prior, no alignment' '$page'"
check "matcher page: the similarity curves and the match graph on the priors" \
  python3 -c "import sys; t = open('$mreport/report.html').read(); sys.exit(not (t.count('fitted power law') == 1 and 'match graph on the image positions' in t))"
# Every SVG is well-formed XML; nothing is fetched (no http, no script).
for p in "$mreport/report.html" "$page"; do
  check "$(basename "$(dirname "$p")")/report.html: well-formed SVG, self-contained" python3 -c "
import re, sys, xml.etree.ElementTree as ET
t = open('$p').read()
svgs = re.findall(r'<svg.*?</svg>', t, re.S)
[ET.fromstring(s) for s in svgs]
sys.exit(not (len(svgs) >= 4 and 'http' not in t.replace('http://www.w3.org/2000/svg', '') and '<script' not in t))"
done

# A report folder that cannot be made is refused before any matching (a
# report that fails later, in the script, is a warning: the matches stay).
cp "$work/db.db" "$work/other.db"
before=$(sha "$work/other.db")
touch "$work/not_a_folder"
if "$COLMAP" vlad_hnsw_matcher --database_path "$work/other.db" \
     --VladHnswMatching.report_path "$work/not_a_folder/report" >"$work/bad_report.log" 2>&1; then
  status=0
else
  status=$?
fi
check "a report_path under a file is refused before matching (exit $status)" \
  bash -c "test $status = 1 && grep -q 'ERROR: --VladHnswMatching.report_path .* is a file, not a folder' '$work/bad_report.log' &&
           ! grep -q '^Matching' '$work/bad_report.log' && test '$before' = \"\$(sha256sum '$work/other.db' | cut -d' ' -f1)\""

# Deterministic: the same inputs twice give the same page.
$tool mapper "$work/db.db" "$work/sparse" "$summary" "$work/again.html" >/dev/null
check "the mapper page is the same when made again" cmp -s "$page" "$work/again.html"
$tool matcher "$work/db.db" "$mreport/summary.json" "$work/again_matcher.html" >/dev/null
check "the matcher page is the same when made again" cmp -s "$mreport/report.html" "$work/again_matcher.html"

# A stock COLMAP model (mapper on the same matches) reports too.
mkdir -p "$work/stock"
"$COLMAP" mapper --database_path "$work/db.db" --image_path "$work/survey/images" \
  --output_path "$work/stock" >"$work/stock.log" 2>&1
check "a stock mapper model gets a report" \
  $tool model "$work/db.db" "$work/stock/0" "$work/stock.html"

# Headless Chromium renders each page; the screenshot is not blank.
chromium_bin=$(command -v chromium || true)
if [[ -z "$chromium_bin" ]]; then
  echo "SKIP: chromium is not installed (scripts/deps.txt installs it); no rendering check"
else
  for p in "$mreport/report.html" "$page" "$work/stock.html"; do
    png=$work/$(basename "$(dirname "$p")")_$(basename "$p" .html).png
    timeout 120 "$chromium_bin" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
      --disable-background-networking --disable-component-update --disable-sync \
      --user-data-dir="$(mktemp -d)" --window-size=1100,1600 --screenshot="$png" "file://$p" \
      >"$work/chromium.log" 2>&1 || true
    check "chromium renders $(basename "$(dirname "$p")")/$(basename "$p") to a screenshot that is not blank" \
      python3 -c "
import struct, sys, zlib
data = open('$png', 'rb').read()
assert data[:8] == b'\x89PNG\r\n\x1a\n'
pos, idat = 8, b''
while pos < len(data):
    n, kind = struct.unpack('>I4s', data[pos:pos + 8])
    if kind == b'IDAT':
        idat += data[pos + 8:pos + 8 + n]
    pos += 12 + n
raw = zlib.decompress(idat)
# Filtered scanlines of a blank page are almost all zero bytes.
sys.exit(not (sum(1 for b in raw if b) > 0.01 * len(raw)))"
  done
fi

finish
