#!/usr/bin/env bash
# End to end: parallel_mapper georeferences its models with the images' GPS
# priors (ParallelMapping.georeference): a generated 40-image survey in
# clusters of 12, its priors 2 m off per axis and two of them 100 m off;
# the models in east-north-up metres about a stated origin, the far priors
# named; clusters no Sim3 merges joined in the priors' frame; without priors
# (or with georeference off) the model of a run without this feature, byte
# for byte; on without priors is refused.
source "$(dirname "$0")/lib.sh"
: "${GEOREFERENCE_TOOL:?set GEOREFERENCE_TOOL to the built georeference_tool}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

make_survey "$work" 4 10 5
logged "$work/priors.log" "$GEOREFERENCE_TOOL" write_priors --database_path "$work/db.db" \
  --truth "$work/survey/truth" --noise 2 --height_noise 2 --outlier_share 0.05 --seed 3
cat "$work/priors.log"
logged "$work/vlad.log" "$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db"
# The same matches without any prior (COLMAP stores a missing one as NULL).
cp "$work/db.db" "$work/no_priors.db"
sqlite3 "$work/no_priors.db" "UPDATE images SET prior_tx = NULL, prior_ty = NULL, prior_tz = NULL;"
before=$(sha "$work/db.db")
num_images=$(sqlite3 "$work/db.db" "SELECT COUNT(*) FROM images;")

# One thread per BA: Ceres's threads sum in another order from run to run,
# and two runs are compared byte for byte below.
pm() { "$COLMAP" parallel_mapper --image_path "$work/survey/images" --Mapper.num_threads 1 \
         --ParallelMapping.max_cluster_size 12 --ParallelMapping.image_overlap 6 "$@"; }

logged "$work/geo.log" pm --database_path "$work/db.db" --output_path "$work/geo"
grep -E 'Position priors|Priors:|aligned to the priors|georeferenced|rejected priors|Camera centres to' \
  "$work/geo.log" || true
summary=$work/geo/summary.json
check "summary.json: georeferenced, with the frame's origin" \
  test "$(json_value "$summary" 'd["georeference"]["georeferenced"] and abs(d["georeference"]["frame"]["origin_latitude"] - 47.3769) < 0.01')" = true
check "georeference.txt beside the model names the frame and its origin" \
  bash -c "grep -qx 'frame ENU' '$work/geo/0/georeference.txt' && grep -q '^origin_latitude 47.37' '$work/geo/0/georeference.txt'"
read -r n rms rms_h rms_z largest <<<"$("$GEOREFERENCE_TOOL" check --model "$work/geo/0" --truth "$work/survey/truth")"
echo "unaligned: $n images, RMS $rms m (east-north $rms_h, height $rms_z), largest $largest"
check "every image registered ($n of $num_images)" test "$n" -eq "$num_images"
check "camera centres within 1 m RMS of the truth with no alignment ($rms m)" \
  python3 -c "import sys; sys.exit(0 if $rms < 1.0 else 1)"
check "the two priors 100 m off are rejected, the others kept" \
  test "$(json_value "$summary" 'd["models"][0]["priors"]["rejected"]')" = 2
check "... and named in the log with their offset" \
  bash -c "grep -A1 'priors rejected' '$work/geo.log' | grep -qE 'rejected priors .*\(([0-9]{2,3})\.[0-9] m\)'"
check "... and in the summary's residuals (offset > 50 m)" \
  test "$(json_value "$summary" 'sorted(round(abs(r["east"]) > 50) for r in d["models"][0]["priors"]["residuals"] if r["rejected"])')" = "[1, 1]"
check "the accepted priors fit within their noise (RMS < 3 m)" \
  test "$(json_value "$summary" 'd["models"][0]["priors"]["rms_horizontal"] < 3 and d["models"][0]["priors"]["rms_height"] < 3')" = true
check "the reprojection error stays below 1 px" \
  test "$(json_value "$summary" 'd["models"][0]["mean_reprojection_error"] < 1')" = true
check_centres "$work/geo/0" "$work/survey/truth" "$num_images" 0.3
check "stock colmap reads the georeferenced model" \
  "$COLMAP" model_analyzer --path "$work/geo/0"
check "the database is unchanged" test "$before" = "$(sha "$work/db.db")"

cp -r "$work/geo/0" "$work/geo_first"
logged "$work/rerun.log" pm --database_path "$work/db.db" --output_path "$work/geo"
check "a rerun reuses the clusters" grep -q "reused from the workspace" "$work/rerun.log"
check "... and writes the same georeferenced model" same_model "$work/geo_first" "$work/geo/0"
check "... with the same origin" cmp -s "$work/geo_first/georeference.txt" "$work/geo/0/georeference.txt"

logged "$work/none.log" pm --database_path "$work/no_priors.db" --output_path "$work/none"
logged "$work/off.log" pm --database_path "$work/db.db" --output_path "$work/off" \
  --ParallelMapping.georeference off
check "without priors: not georeferenced, and says why" \
  grep -q "Position priors: not georeferenced: 0 of $num_images images" "$work/none.log"
check "... no georeference.txt" test ! -e "$work/none/0/georeference.txt"
check "georeference off on the database with priors gives the model without priors, byte for byte" \
  same_model "$work/off/0" "$work/none/0"
check "... and its summary says so" \
  test "$(json_value "$work/off/summary.json" 'd["georeference"]["georeferenced"]')" = false

# A merge no Sim3 can make (a common-point minimum no pair reaches): without
# priors the clusters stay apart; in the priors' frame they merge as they
# stand, and the refinement joins them.
logged "$work/apart.log" pm --database_path "$work/no_priors.db" --output_path "$work/apart" \
  --ParallelMapping.merge_min_common_points 1000000
logged "$work/rescued.log" pm --database_path "$work/db.db" --output_path "$work/rescued" \
  --ParallelMapping.merge_min_common_points 1000000
grep -E "Merge model" "$work/rescued.log" | head -4 || true
check "without priors the clusters that no Sim3 merges stay apart ($(json_value "$work/apart/summary.json" 'len(d["models"])') models)" \
  test "$(json_value "$work/apart/summary.json" 'len(d["models"]) > 1')" = true
check "with priors they merge in the priors' frame, into one model" \
  test "$(json_value "$work/rescued/summary.json" 'len(d["models"]) == 1 and all(m["by_priors"] for m in d["merges"] if m["success"]) and any(m["success"] for m in d["merges"])')" = true
check "... the log says why, with how far apart the common images were" \
  grep -qE "too few common points; merged in the priors' frame \(common images [0-9.]+ m apart\)" "$work/rescued.log"
read -r n rms _ <<<"$("$GEOREFERENCE_TOOL" check --model "$work/rescued/0" --truth "$work/survey/truth")"
check "... every image registered ($n), within 1 m RMS of the truth unaligned ($rms m)" \
  python3 -c "import sys; sys.exit(0 if $n == $num_images and $rms < 1.0 else 1)"
check "... below 1 px" \
  test "$(json_value "$work/rescued/summary.json" 'd["models"][0]["mean_reprojection_error"] < 1')" = true
check_centres "$work/rescued/0" "$work/survey/truth" "$num_images" 0.3

status=0
pm --database_path "$work/no_priors.db" --output_path "$work/on" \
  --ParallelMapping.georeference on >"$work/on.log" 2>&1 || status=$?
check "georeference on without priors is refused" test "$status" -ne 0
check "... naming the count and what to do" \
  grep -q "georeference on, but only 0 of $num_images images have a usable GPS prior.*georeference off" "$work/on.log"
status=0
pm --database_path "$work/db.db" --output_path "$work/typo" \
  --ParallelMapping.georeference yes >"$work/typo.log" 2>&1 || status=$?
check "a mode typo is refused, naming the allowed values" \
  bash -c "[[ $status -ne 0 ]] && grep -q \"georeference 'yes' is not one of: auto, on, off\" '$work/typo.log'"
finish
