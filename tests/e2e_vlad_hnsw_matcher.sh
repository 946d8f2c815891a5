#!/usr/bin/env bash
# End to end, as a user runs it: feature_extractor -> vlad_hnsw_matcher ->
# mapper on a generated survey, compared with exhaustive_matcher.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# GPS as a consumer receiver gives it: 5 m per axis (the matcher gates the
# VLAD pairs by it, --VladHnswMatching.use_priors auto).
make_survey "$work" 4 10 3 --gps_noise 5
num_images=$(sqlite3 "$work/db.db" "SELECT COUNT(*) FROM images;")
cp "$work/db.db" "$work/exhaustive.db"
cp "$work/db.db" "$work/features.db"
cp "$work/db.db" "$work/expanded.db"

"$COLMAP" exhaustive_matcher --database_path "$work/exhaustive.db" \
  --SiftMatching.use_gpu 0 >"$work/exhaustive.log" 2>&1
"$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db" \
  --VladHnswMatching.match_list_path "$work/pairs.txt" \
  --VladHnswMatching.summary_path "$work/vlad.json" >"$work/vlad.log" 2>&1
cat "$work/vlad.log" | grep -E '^(Retrieval|Elapsed|Matching):' || true

verified_pairs "$work/exhaustive.db" >"$work/exhaustive.pairs"
verified_pairs "$work/db.db" >"$work/vlad.pairs"
num_exhaustive=$(wc -l <"$work/exhaustive.pairs")
num_common=$(LC_ALL=C comm -12 "$work/exhaustive.pairs" "$work/vlad.pairs" | wc -l)
num_retrieved=$(wc -l <"$work/pairs.txt")
echo "exhaustive verified pairs: $num_exhaustive, ours verified: $(wc -l <"$work/vlad.pairs")," \
     "common: $num_common, retrieved: $num_retrieved"
check "exhaustive_matcher verifies pairs at all" test "$num_exhaustive" -gt "$num_images"
# What our retrieval decides, against exhaustive matching as the truth: the
# pairs it chose verify (precision), and they hold each image's strongest
# partners (the K with the most verified inliers under exhaustive matching).
read -r _ precision strong5 strong10 <<<"$(python3 "$(dirname "$0")/../tools/pair_metrics.py" strong \
  "$work/pairs.txt" "$work/exhaustive.db" 5 10)"
echo "retrieved pairs against exhaustive matching: precision $precision, strong-partner recall K=5 $strong5, K=10 $strong10"
check "retrieved pairs verify under exhaustive matching: precision >= 0.95 ($precision)" \
  python3 -c "import sys; sys.exit(0 if $precision >= 0.95 else 1)"
check "each image's 10 strongest partners retrieved: recall >= 0.98 ($strong10)" \
  python3 -c "import sys; sys.exit(0 if $strong10 >= 0.98 else 1)"
check "the summary says every image was gated by its GPS prior" \
  test "$(json_value "$work/vlad.json" '(d["retrieval"]["priors"]["gated"], d["retrieval"]["priors"]["usable"])')" = \
       "(True, $num_images)"
# The paper's method (priors off) on the same features: the priors must add
# strong partners at no loss of precision.
cp "$work/features.db" "$work/paper.db"
"$COLMAP" vlad_hnsw_matcher --database_path "$work/paper.db" --VladHnswMatching.use_priors off \
  --VladHnswMatching.retrieval_only 1 --VladHnswMatching.match_list_path "$work/paper_pairs.txt" \
  >"$work/paper.log" 2>&1
read -r _ paper_precision _ paper_strong10 <<<"$(python3 "$(dirname "$0")/../tools/pair_metrics.py" strong \
  "$work/paper_pairs.txt" "$work/exhaustive.db" 5 10)"
echo "priors off (paper): precision $paper_precision, strong-partner recall K=10 $paper_strong10"
check "priors raise the strong-partner recall over the paper's method ($paper_strong10 -> $strong10)" \
  python3 -c "import sys; sys.exit(0 if $strong10 > $paper_strong10 and $precision >= $paper_precision - 0.02 else 1)"
check "the summary counts the retrieved pairs ($(json_value "$work/vlad.json" 'd["retrieval"]["pairs"]'))" \
  test "$(json_value "$work/vlad.json" 'd["retrieval"]["pairs"]')" -eq "$num_retrieved"
check "... and says every one was matched now, in the first round or after it, and the run is complete" \
  test "$(json_value "$work/vlad.json" 'sum(x["matched_now"] for x in d["stages"]) == '"$num_retrieved"' and d["complete"]')" = true
check "... and as many verified pairs as the database holds" \
  test "$(stage_value "$work/vlad.json" matching verified)" -eq "$(wc -l <"$work/vlad.pairs")"
# The learned gate (retrieval/footprint.h): the first round's pairs, within
# 2 local spacings, all verify, and they fit a footprint; its gate keeps
# them and chooses the rest.
first_round=$(stage_value "$work/vlad.json" "first round" pairs)
check "the first round's $first_round pairs all verified" \
  test "$(stage_value "$work/vlad.json" "first round" verified)" -eq "$first_round"
check "... and the gate was learned from them, reaching beyond the first round" \
  test "$(json_value "$work/vlad.json" 'd["retrieval"]["learned_gate"]["fitted"] and d["retrieval"]["priors"]["gate_spacings"] > 2')" = true
check "... and its pairs are among the retrieved ones" \
  test "$(stage_value "$work/vlad.json" matching already_matched)" -eq "$first_round"
check "fewer pairs matched than exhaustive" \
  test "$num_retrieved" -lt $((num_images * (num_images - 1) / 2))
read -r _ precision recall <<<"$(python3 "$(dirname "$0")/../tools/pair_metrics.py" score \
  "$work/pairs.txt" "$work/survey/truth_pairs.txt")"
echo "retrieved pairs against the simulator's footprint truth: precision $precision, recall $recall"
check "precision >= 0.9 against the footprint-overlap truth ($precision)" \
  python3 -c "import sys; sys.exit(0 if $precision >= 0.9 else 1)"
check "recall >= 0.5 against the footprint-overlap truth ($recall)" \
  python3 -c "import sys; sys.exit(0 if $recall >= 0.5 else 1)"
check "match list has one 'name1 name2' line per pair" \
  bash -c "awk 'NF != 2 { exit 1 }' '$work/pairs.txt'"

# Match-graph expansion (an option; the paper's method stops at retrieval):
# two rounds must bring the verified pairs to >= 90 % of exhaustive's.
"$COLMAP" vlad_hnsw_matcher --database_path "$work/expanded.db" \
  --VladHnswMatching.transitive_iterations 2 \
  --VladHnswMatching.summary_path "$work/expanded.json" >"$work/expanded.log" 2>&1
grep -E '^(Matching|Expansion [0-9]):' "$work/expanded.log" || true
verified_pairs "$work/expanded.db" >"$work/expanded.pairs"
num_common_expanded=$(LC_ALL=C comm -12 "$work/exhaustive.pairs" "$work/expanded.pairs" | wc -l)
check "with 2 expansion rounds >= 90 % of exhaustive's verified pairs ($num_common_expanded of $num_exhaustive)" \
  test $((100 * num_common_expanded)) -ge $((90 * num_exhaustive))
check "the summary has the matching stage and both expansion rounds" \
  test "$(json_value "$work/expanded.json" '[x["name"] for x in d["stages"]]')" = \
       "['first round', 'matching', 'expansion 1', 'expansion 2']"
check "... and the rounds matched new pairs" \
  test "$(stage_value "$work/expanded.json" "expansion 1" matched_now)" -gt 0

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
  test "$(json_value "$work/vlad2.json" '[(x["already_matched"], x["matched_now"]) for x in d["stages"]]')" = \
       "[($first_round, 0), ($num_retrieved, 0)]"
check "second run leaves the database byte-identical" test "$before" = "$(sha "$work/db.db")"

# retrieval_only learns the gate from the first-round verifications the
# database holds: on the matched database it lists the pairs the run
# matched; on features alone it cannot learn, says so, and uses the fixed
# gate.
"$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db" --VladHnswMatching.retrieval_only 1 \
  --VladHnswMatching.match_list_path "$work/again.txt" >"$work/again.log" 2>&1
check "retrieval_only on the matched database lists the pairs the run matched" \
  cmp -s "$work/pairs.txt" "$work/again.txt"
"$COLMAP" vlad_hnsw_matcher --database_path "$work/features.db" --VladHnswMatching.retrieval_only 1 \
  --VladHnswMatching.match_list_path "$work/fixed.txt" >"$work/fixed.log" 2>&1
check "... on features alone it warns that the gate could not be learned, 0 of $first_round verified" \
  grep -q "the gate could not be learned: 0 of $first_round first-round pairs verified" "$work/fixed.log"
check "... and lists the pairs of the fixed gate" test "$(wc -l <"$work/fixed.txt")" -gt "$first_round"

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
