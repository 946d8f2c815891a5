#!/usr/bin/env bash
# End to end: feature_extractor -> vlad_hnsw_matcher -> parallel_mapper on a
# generated 40-image survey split into >= 3 clusters; plus its bad input.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

make_survey "$work" 4 10 3
cp "$work/db.db" "$work/features_only.db"
"$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db" >"$work/vlad.log" 2>&1
num_images=$(sqlite3 "$work/db.db" "SELECT COUNT(*) FROM images;")
before=$(sha "$work/db.db")

pm_base() { "$COLMAP" parallel_mapper --database_path "$work/db.db" \
              --image_path "$work/survey/images" "$@"; }
pm() { pm_base --ParallelMapping.max_cluster_size 12 --ParallelMapping.image_overlap 6 "$@"; }

pm --output_path "$work/sparse" >"$work/pm.log" 2>&1
grep -E '^  (Cut|Cluster|Merge)|tie points|^  Model|^Elapsed: partition' "$work/pm.log" || true
summary=$work/sparse/summary.json
num_clusters=$(json_value "$summary" 'len(d["clusters"])')
check "at least three clusters ($num_clusters)" test "$num_clusters" -ge 3
# (Not anchored at the line's start: the line is one write, but COLMAP's
# mapper on another cluster's thread writes its own lines piece by piece,
# and ours can land between two pieces of one of them.)
check "a line per cluster as it is mapped, with the time left" \
  progress_lines "$work/pm.log" "  Cluster [0-9]+ mapped \[([0-9]+)/([0-9]+)\]: "
check "every merge succeeded" \
  test "$(json_value "$summary" 'all(m["success"] for m in d["merges"]) and len(d["merges"]) > 0')" = true
check "the final BA converged" \
  test "$(json_value "$summary" 'd["models"][0]["final_refinement"]["tie_adjustment"]')" = converged
"$COLMAP" model_analyzer --path "$work/sparse/0" >"$work/analyzer.log" 2>&1
grep -E 'Registered images|Points|Mean reprojection error' "$work/analyzer.log" || true
registered=$(grep -oP 'Registered images: \K[0-9]+' "$work/analyzer.log" || echo 0)
points=$(grep -oP '^Points: \K[0-9]+' "$work/analyzer.log" || echo 0)
error=$(grep -oP 'Mean reprojection error: \K[0-9.]+' "$work/analyzer.log" || echo 99)
check "summary.json says what model_analyzer says (images, points, error)" \
  test "$(json_value "$summary" '(d["models"][0]["registered"], d["models"][0]["points"], "%.6f" % d["models"][0]["mean_reprojection_error"])')" = \
       "($registered, $points, '$error')"
check "one model" test ! -d "$work/sparse/1"
check "every image registered ($registered of $num_images)" test "$registered" -eq "$num_images"
check "mean reprojection error < 1 px ($error)" python3 -c "import sys; sys.exit(0 if $error < 1 else 1)"
check_centres "$work/sparse/0" "$work/survey/truth" "$num_images" 0.3
check "stock colmap reads the model" \
  "$COLMAP" model_converter --input_path "$work/sparse/0" --output_path "$work/model.txt.ply" --output_type PLY
check "the database is unchanged" test "$before" = "$(sha "$work/db.db")"
check "project.ini holds our options too" \
  grep -qx "max_cluster_size=12" "$work/sparse/0/project.ini"
check "... under their section" grep -qx "\[ParallelMapping\]" "$work/sparse/0/project.ini"
check "... and COLMAP's --random_seed, as colmap mapper writes it" \
  grep -qx "random_seed=0" "$work/sparse/0/project.ini"

# An output folder with models of another run (no workspace of these inputs),
# beside a file of the user's that no run writes.
mkdir -p "$work/foreign"
cp -r "$work/sparse/0" "$work/foreign/0"
echo "the user's" >"$work/foreign/notes.txt"
status=0
pm --output_path "$work/foreign" >"$work/again.log" 2>&1 || status=$?
check "an output folder with an earlier run's models is refused" test "$status" -ne 0
check "... with a message naming them and --overwrite" \
  grep -q "holds the models of an earlier run.*pass --overwrite 1" "$work/again.log"
check "--overwrite 1 replaces the models" pm --output_path "$work/foreign" --overwrite 1 \
  >"$work/overwrite.log" 2>&1
check "... and maps afresh (no cluster reused)" \
  test "$(json_value "$work/foreign/summary.json" 'not any(c["reused"] for c in d["clusters"]) and not d["partition_reused"]')" = true
check "... writing a new model in place of the old one" \
  bash -c "'$COLMAP' model_analyzer --path '$work/foreign/0' 2>&1 | grep -q 'Registered images: $num_images'"
check "... and leaving the user's file alone" grep -qx "the user's" "$work/foreign/notes.txt"

# Two surveys that share nothing: one model per connected part.
# The same world 5 km away: no view overlaps the first survey.
"$SURVEY_SIMULATOR" --output "$work/other" --strips 2 --stations_per_strip 6 --seed 3 \
  --origin_x 5000 --prefix other >/dev/null
cp "$work/survey/images/"*.jpg "$work/other/images/"
"$COLMAP" feature_extractor --database_path "$work/two.db" --image_path "$work/other/images" \
  --SiftExtraction.use_gpu 0 --ImageReader.single_camera 1 >"$work/two_fe.log" 2>&1
"$COLMAP" vlad_hnsw_matcher --database_path "$work/two.db" >"$work/two_vlad.log" 2>&1
"$COLMAP" parallel_mapper --database_path "$work/two.db" --image_path "$work/other/images" \
  --output_path "$work/two" --ParallelMapping.max_cluster_size 12 \
  --ParallelMapping.image_overlap 6 >"$work/two.log" 2>&1
grep -E '^  Model' "$work/two.log" || true
reg0=$(num_registered "$COLMAP" "$work/two/0")
reg1=$(num_registered "$COLMAP" "$work/two/1")
check "a disconnected view graph gives one model per part (40 + 12: $reg0 + $reg1)" \
  test "$reg0" -eq 40 -a "$reg1" -eq 12

status=0
"$COLMAP" parallel_mapper --database_path "$work/features_only.db" \
  --image_path "$work/survey/images" --output_path "$work/none" >"$work/none.log" 2>&1 || status=$?
check "no verified pairs is an error" test "$status" -ne 0
check "... that says so" grep -q "no image pairs with >= 15 verified inliers" "$work/none.log"

status=0
pm_base --output_path "$work/sparse" --ParallelMapping.max_cluster_size 1 >"$work/bad.log" 2>&1 || status=$?
check "max_cluster_size 1 is rejected" test "$status" -ne 0
check "... by its check" grep -q "max_cluster_size" "$work/bad.log"
status=0
pm_base --output_path "$work/small" --ParallelMapping.max_cluster_size 3 \
  --ParallelMapping.image_overlap 2 >"$work/small.log" 2>&1 || status=$?
check "clusters smaller than Mapper.min_model_size are rejected" test "$status" -ne 0
check "... with a message naming the option" grep -q "raise --ParallelMapping.max_cluster_size" "$work/small.log"
check "... and no output written" test ! -e "$work/small"

# Started directly (not through pm): a background shell function would get
# the signal instead of colmap.
"$COLMAP" parallel_mapper --database_path "$work/db.db" --image_path "$work/survey/images" \
  --ParallelMapping.max_cluster_size 12 --ParallelMapping.image_overlap 6 \
  --output_path "$work/interrupted" >"$work/int.log" 2>&1 &
pid=$!
# A second into the clusters' mapping (each takes ~10 s here).
wait_for_line "Mapping the clusters" "$work/int.log" 600 || true
sleep 1
kill -INT "$pid"
status=0
wait "$pid" || status=$?
check "interrupted run exits 130" test "$status" -eq 130
check "interrupted run writes no model" test ! -e "$work/interrupted/0"
check "... and says a rerun continues" grep -q "run the same command again to continue" "$work/int.log"
check "interrupted run leaves the database unchanged" test "$before" = "$(sha "$work/db.db")"

finish
