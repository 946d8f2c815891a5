#!/usr/bin/env bash
# End to end, as a user runs it: feature_extractor -> vlad_hnsw_matcher ->
# mapper on a generated survey, compared with matching every pair.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# GPS as a consumer receiver gives it: 5 m per axis (the matcher gates the
# VLAD pairs by it, --VladHnswMatching.use_priors auto).
make_survey "$work" 4 10 3 --gps_noise 5
num_images=$(sqlite3 "$work/db.db" "SELECT COUNT(*) FROM images;")
cp "$work/db.db" "$work/exhaustive.db"
cp "$work/db.db" "$work/features.db"

# The reference: every pair of the survey matched and verified, by our
# exact matcher (the matches of COLMAP's brute-force matcher, 8x faster than
# exhaustive_matcher's FLANN; COLMAP's own matcher is compared below on the
# retrieved pairs).
"$COLMAP" vlad_hnsw_matcher --database_path "$work/exhaustive.db" \
  --VladHnswMatching.use_priors off --VladHnswMatching.selection fixed \
  --VladHnswMatching.fixed_num_neighbors $((num_images - 1)) \
  --VladHnswMatching.expansion_rounds 0 --VladHnswMatching.pretest_retrieved 0 \
  --VladHnswMatching.topup_min_partners 0 >"$work/exhaustive.log" 2>&1
check "the reference matched every pair" \
  test "$(sqlite3 "$work/exhaustive.db" 'SELECT COUNT(*) FROM matches;')" -eq $((num_images * (num_images - 1) / 2))
check "... saying after each block the time elapsed and left" \
  progress_lines "$work/exhaustive.log" "^Matching block \[([0-9]+)/([0-9]+)\] in "
# The defaults: VLAD's adaptive cut, less the pairs beyond 30 local spacings
# of the GPS priors, pretested; then two
# rounds of expansion chained by their verified matches, then the top-up of
# the weakly connected images.
"$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db" \
  --VladHnswMatching.match_list_path "$work/pairs.txt" \
  --VladHnswMatching.summary_path "$work/vlad.json" >"$work/vlad.log" 2>&1
cat "$work/vlad.log" | grep -E '^(Retrieval|Elapsed|Matching|Expansion [0-9]|Pretest of|Top-up):' || true

verified_pairs "$work/exhaustive.db" >"$work/exhaustive.pairs"
verified_pairs "$work/db.db" >"$work/vlad.pairs"
python3 "$(dirname "$0")/../tools/pair_metrics.py" matched "$work/db.db" >"$work/matched.txt"
num_exhaustive=$(wc -l <"$work/exhaustive.pairs")
num_common=$(LC_ALL=C comm -12 "$work/exhaustive.pairs" "$work/vlad.pairs" | wc -l)
num_retrieved=$(wc -l <"$work/pairs.txt")
num_matched=$(wc -l <"$work/matched.txt")
echo "exhaustive verified pairs: $num_exhaustive, ours verified: $(wc -l <"$work/vlad.pairs")," \
     "common: $num_common, retrieved: $num_retrieved, matched in all: $num_matched"
check "the all-pairs reference verifies pairs at all" test "$num_exhaustive" -gt "$num_images"
# What our matcher decides, against exhaustive matching as the truth: the
# pairs it matched verify (precision), and they hold each image's strongest
# partners (the K with the most verified inliers under exhaustive matching).
read -r _ precision strong5 strong10 <<<"$(python3 "$(dirname "$0")/../tools/pair_metrics.py" strong \
  "$work/matched.txt" "$work/exhaustive.db" 5 10)"
echo "matched pairs against exhaustive matching: precision $precision, strong-partner recall K=5 $strong5, K=10 $strong10"
check "matched pairs verify under exhaustive matching: precision >= 0.95 ($precision)" \
  python3 -c "import sys; sys.exit(0 if $precision >= 0.95 else 1)"
check "each image's 10 strongest partners matched: recall >= 0.98 ($strong10)" \
  python3 -c "import sys; sys.exit(0 if $strong10 >= 0.98 else 1)"
check "the summary says every image was gated by its GPS prior" \
  test "$(json_value "$work/vlad.json" '(d["retrieval"]["priors"]["gated"], d["retrieval"]["priors"]["usable"])')" = \
       "(True, $num_images)"
# The paper's method (priors off, no expansion, no pretest) on the same
# features: ours must hold more strong partners at no loss of precision.
cp "$work/features.db" "$work/paper.db"
"$COLMAP" vlad_hnsw_matcher --database_path "$work/paper.db" --VladHnswMatching.use_priors off \
  --VladHnswMatching.expansion_rounds 0 --VladHnswMatching.pretest_retrieved 0 \
  --VladHnswMatching.topup_min_partners 0 \
  --VladHnswMatching.retrieval_only 1 --VladHnswMatching.match_list_path "$work/paper_pairs.txt" \
  >"$work/paper.log" 2>&1
read -r _ paper_precision _ paper_strong10 <<<"$(python3 "$(dirname "$0")/../tools/pair_metrics.py" strong \
  "$work/paper_pairs.txt" "$work/exhaustive.db" 5 10)"
echo "priors off, no expansion (paper): precision $paper_precision, strong-partner recall K=10 $paper_strong10"
check "the defaults raise the strong-partner recall over the paper's method ($paper_strong10 -> $strong10)" \
  python3 -c "import sys; sys.exit(0 if $strong10 > $paper_strong10 and $precision >= $paper_precision - 0.02 else 1)"
check "the summary counts the retrieved pairs ($(json_value "$work/vlad.json" 'd["retrieval"]["pairs"]'))" \
  test "$(json_value "$work/vlad.json" 'd["retrieval"]["pairs"]')" -eq "$num_retrieved"
check "... and the stages: matching, both expansion rounds, their follow-ups, the top-up ($(json_value "$work/vlad.json" '[x["name"] for x in d["stages"]]'))" \
  test "$(json_value "$work/vlad.json" '(lambda n: len(n) >= 4 and n == ["matching"] + ["expansion %d" % (i + 1) for i in range(len(n) - 2)] + ["top-up"])([x["name"] for x in d["stages"]])')" = true
candidates=$(json_value "$work/vlad.json" 'd["stages"][0]["pretest"]["candidates"]')
tested=$(json_value "$work/vlad.json" 'd["stages"][0]["pretest"]["tested"]')
passed=$(json_value "$work/vlad.json" 'd["stages"][0]["pretest"]["passed"]')
# (Pairs of two images with at most 2,000 features pass untested.)
check "the pretest had every retrieved pair ($candidates), tested $tested, and the $passed that passed were matched" \
  test "$candidates" -eq "$num_retrieved" -a "$tested" -gt 0 -a "$tested" -le "$candidates" \
       -a "$passed" -eq "$(stage_value "$work/vlad.json" matching pairs)"
check "... and the top-up's pairs were pretested too, the passing ones matched" \
  test "$(json_value "$work/vlad.json" 'd["stages"][3]["pretest"]["passed"] == d["stages"][3]["pairs"] <= d["stages"][3]["pretest"]["candidates"]')" = true
check "... each pair matched now, once, and the run is complete" \
  test "$(json_value "$work/vlad.json" 'sum(x["matched_now"] for x in d["stages"]) == '"$num_matched"' and d["complete"]')" = true
check "... and as many verified pairs as the database holds" \
  test "$(json_value "$work/vlad.json" 'sum(x["verified"] for x in d["stages"])')" -eq "$(wc -l <"$work/vlad.pairs")"
exp_pairs=$(json_value "$work/vlad.json" 'sum(x["matched_now"] for x in d["stages"][1:3])')
exp_verified=$(json_value "$work/vlad.json" 'sum(x["verified"] for x in d["stages"][1:3])')
check "the expansion matched new pairs, >= 95 % of them verified ($exp_verified of $exp_pairs)" \
  test "$exp_pairs" -gt 0 -a $((100 * exp_verified)) -ge $((95 * exp_pairs))
check "fewer pairs matched than exhaustive" \
  test "$num_matched" -lt $((num_images * (num_images - 1) / 2))
# Against the simulator's footprint truth (>= 20 % overlap): the retrieved
# near pairs all overlap, and the matched ones hold every overlapping pair
# (the expansion also matches pairs of less overlap that verify).
read -r _ r_precision _ <<<"$(python3 "$(dirname "$0")/../tools/pair_metrics.py" score \
  "$work/pairs.txt" "$work/survey/truth_pairs.txt")"
read -r _ _ recall <<<"$(python3 "$(dirname "$0")/../tools/pair_metrics.py" score \
  "$work/matched.txt" "$work/survey/truth_pairs.txt")"
echo "against the simulator's footprint truth: retrieved precision $r_precision, matched recall $recall"
check "retrieved pairs: precision >= 0.9 against the footprint-overlap truth ($r_precision)" \
  python3 -c "import sys; sys.exit(0 if $r_precision >= 0.9 else 1)"
check "matched pairs: recall >= 0.9 against the footprint-overlap truth ($recall)" \
  python3 -c "import sys; sys.exit(0 if $recall >= 0.9 else 1)"
check "match list has one 'name1 name2' line per pair" \
  bash -c "awk 'NF != 2 { exit 1 }' '$work/pairs.txt'"

# The defaults retrieve exactly the pairs VLAD alone retrieves: the priors
# only veto (retrieval/position_priors.h), and no pair lies beyond 30 local
# spacings here.
"$COLMAP" vlad_hnsw_matcher --database_path "$work/features.db" --VladHnswMatching.retrieval_only 1 \
  --VladHnswMatching.use_priors off \
  --VladHnswMatching.match_list_path "$work/off_pairs.txt" >"$work/off.log" 2>&1
sort "$work/off_pairs.txt" >"$work/off_sorted.txt"
sort "$work/pairs.txt" >"$work/defaults_sorted.txt"
check "the defaults retrieve the pairs of use_priors off ($(wc -l <"$work/off_pairs.txt")), no more ($num_retrieved)" \
  cmp -s "$work/off_sorted.txt" "$work/defaults_sorted.txt"
check "... and the log says how the priors chose them" \
  grep -q "VLAD's pairs beyond 30 local spacings vetoed$" "$work/vlad.log"

# Our exact matching against COLMAP's own matcher (matches_importer, FLANN)
# on the same pairs: the pairs COLMAP verifies we verify, with as many
# inliers (exact search finds slightly more matches than FLANN's approximate
# one; docs/benchmarks.md, Matching).
cp "$work/features.db" "$work/stock.db"
"$COLMAP" matches_importer --database_path "$work/stock.db" \
  --match_list_path "$work/pairs.txt" --match_type pairs \
  --SiftMatching.use_gpu 0 >"$work/stock.log" 2>&1
read -r stock_ok ours_ok share mean_ratio _ <<<"$(python3 "$(dirname "$0")/../tools/pair_metrics.py" \
  agree "$work/stock.db" "$work/db.db")"
echo "COLMAP's matcher verifies $stock_ok of the pairs, ours $ours_ok; share $share, inliers ours/COLMAP $mean_ratio"
check "exact matching verifies >= 99 % of the pairs COLMAP's matcher verifies" \
  python3 -c "import sys; sys.exit(not $share >= 0.99)"
check "... with 0.98-1.05x COLMAP's inlier counts on average" \
  python3 -c "import sys; sys.exit(not 0.98 <= $mean_ratio <= 1.05)"

# A second run matches nothing again and leaves the database as it was.
before=$(sha "$work/db.db")
"$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db" \
  --VladHnswMatching.summary_path "$work/vlad2.json" >"$work/vlad2.log" 2>&1
check "second run skips every pair" \
  test "$(json_value "$work/vlad2.json" 'sum(x["matched_now"] for x in d["stages"]) == 0 and sum(x["already_matched"] for x in d["stages"]) == '"$num_matched")" = true
check "second run leaves the database byte-identical" test "$before" = "$(sha "$work/db.db")"

# retrieval_only on features alone lists the pairs the full run retrieved,
# and says what it does not run.
"$COLMAP" vlad_hnsw_matcher --database_path "$work/features.db" --VladHnswMatching.retrieval_only 1 \
  --VladHnswMatching.match_list_path "$work/again.txt" >"$work/again.log" 2>&1
check "retrieval_only lists the pairs the full run retrieved" cmp -s "$work/again.txt" "$work/pairs.txt"
check "... and says the expansion rounds are not run" \
  grep -q "the 2 match-graph expansion rounds need matching and are not run" "$work/again.log"
check "... nor the pretest and the top-up" \
  grep -q "the pretest and the top-up are part of the matching and are not run" "$work/again.log"

mkdir -p "$work/sparse"
"$COLMAP" mapper --database_path "$work/db.db" --image_path "$work/survey/images" \
  --output_path "$work/sparse" >"$work/mapper.log" 2>&1
"$COLMAP" model_analyzer --path "$work/sparse/0" >"$work/analyzer.log" 2>&1
cat "$work/analyzer.log" | grep -E 'Registered images|Mean reprojection error' || true
registered=$(grep -oP 'Registered images: \K[0-9]+' "$work/analyzer.log" || echo 0)
check "mapper registers all $num_images images in one model" test "$registered" -eq "$num_images"
check "mapper made exactly one model" test ! -d "$work/sparse/1"
check_centres "$work/sparse/0" "$work/survey/truth" "$num_images" 0.3

finish
