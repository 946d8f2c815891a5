#!/usr/bin/env bash
# End to end on a dense survey (90 % forward, 80 % side overlap, so every
# image has many verified partners): parallel_mapper forced into >= 3
# clusters must give a model as good as COLMAP's mapper on the same database
# (issue 12): points and mean track length within 3 % of mapper's, mean
# reprojection error at most 0.02 px above it, every image registered. With
# both refinement schedules: the default for a model this small, COLMAP's
# own (all points, squared), whose cameras must lie nearer mapper's model
# than the tie-point schedule's; and the tie-point schedule of larger
# models (forced), whose cameras must be no farther from the truth than
# mapper's.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

make_survey "$work" 4 9 11 --forward_overlap 0.9 --side_overlap 0.8
# The test is about mapping a dense graph: each image's 15 best VLAD
# neighbours (a pair kept by either image: over 15 verified partners). Without
# the expansion rounds: with them nearly every pair is matched, and stock
# mapper alone took over 9 minutes on it (2026-12-20).
"$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db" \
  --VladHnswMatching.selection fixed --VladHnswMatching.fixed_num_neighbors 15 \
  --VladHnswMatching.expansion_rounds 0 >"$work/vlad.log" 2>&1
num_images=$(sqlite3 "$work/db.db" "SELECT COUNT(*) FROM images;")
partners=$(sqlite3 "$work/db.db" "SELECT printf('%.1f', 2.0 * COUNT(*) / $num_images)
  FROM two_view_geometries WHERE rows >= 15;")
echo "verified partners per image: $partners"

mkdir -p "$work/mapper"
"$COLMAP" mapper --database_path "$work/db.db" --image_path "$work/survey/images" \
  --output_path "$work/mapper" >"$work/mapper.log" 2>&1
"$COLMAP" parallel_mapper --database_path "$work/db.db" --image_path "$work/survey/images" \
  --output_path "$work/parallel" --ParallelMapping.max_cluster_size 12 \
  --ParallelMapping.image_overlap 4 >"$work/parallel.log" 2>&1
grep -E '^  (Cluster [0-9]+: .*points|Merge|    points)|tie points|BA' "$work/parallel.log" || true

stats() {
  "$COLMAP" model_analyzer --path "$1" >"$1.analyzer" 2>&1
  python3 "$(dirname "$0")/../tools/model_stats.py" analyzer "$1.analyzer"
}
read -r m_reg m_points m_track m_error <<<"$(stats "$work/mapper/0")"
read -r p_reg p_points p_track p_error <<<"$(stats "$work/parallel/0")"
echo "mapper:          $m_reg images, $m_points points, track $m_track, $m_error px"
echo "parallel_mapper: $p_reg images, $p_points points, track $p_track, $p_error px"

# within A B SHARE: A differs from B by at most SHARE of B.
within() { python3 -c "import sys; sys.exit(0 if abs($1 - $2) <= $3 * $2 else 1)"; }

num_clusters=$(json_value "$work/parallel/summary.json" 'len(d["clusters"])')
check "at least three clusters ($num_clusters)" test "$num_clusters" -ge 3
check "a dense graph (>= 15 verified partners per image: $partners)" \
  python3 -c "import sys; sys.exit(0 if $partners >= 15 else 1)"
check "every image registered by both ($m_reg, $p_reg of $num_images)" \
  test "$m_reg" -eq "$num_images" -a "$p_reg" -eq "$num_images"
check "points within 3 % of mapper's ($p_points vs $m_points)" \
  within "$p_points" "$m_points" 0.03
check "mean track length within 3 % of mapper's ($p_track vs $m_track)" \
  within "$p_track" "$m_track" 0.03
check "mean reprojection error <= mapper's + 0.02 px ($p_error vs $m_error)" \
  python3 -c "import sys; sys.exit(0 if $p_error <= $m_error + 0.02 else 1)"
check "the merges say what became of the points (kept + fused + dropped = points of b)" \
  test "$(json_value "$work/parallel/summary.json" 'all(m["points_kept"] + m["points_fused"] + m["points_dropped_conflicting"] == m["points_b"] for m in d["merges"] if m["success"]) and len(d["merges"]) >= 2')" = true
check "... and the log too" grep -q "kept, .* fused" "$work/parallel.log"
check_centres "$work/parallel/0" "$work/survey/truth" "$num_images" 0.3
check "a model this small takes COLMAP's refinement, which ran and converged" \
  test "$(json_value "$work/parallel/summary.json" 'd["models"][0]["final_refinement"]["schedule"] == "colmap" and d["models"][0]["final_refinement"]["all_points_rounds"] >= 1 and d["models"][0]["final_refinement"]["all_points_adjustment"] == "converged"')" = true
check "... and the log says so" grep -q "COLMAP's refinement (all points, squared loss, to convergence)" "$work/parallel.log"
check "... with its rounds" grep -q "Global refinement on all points: [0-9]* rounds, the last BA converged" "$work/parallel.log"

# The tie-point schedule of models above colmap_refinement_max_images.
"$COLMAP" parallel_mapper --database_path "$work/db.db" --image_path "$work/survey/images" \
  --output_path "$work/tie_points" --ParallelMapping.max_cluster_size 12 \
  --ParallelMapping.image_overlap 4 --ParallelMapping.colmap_refinement_max_images 0 \
  --ParallelMapping.write_report 0 >"$work/tie_points.log" 2>&1
read -r t_reg t_points t_track t_error <<<"$(stats "$work/tie_points/0")"
echo "parallel_mapper, tie-point schedule: $t_reg images, $t_points points, track $t_track, $t_error px"
check "tie points: the schedule, without the all-points refinement" \
  test "$(json_value "$work/tie_points/summary.json" 'd["models"][0]["final_refinement"]["schedule"] == "tie_points" and d["models"][0]["final_refinement"]["all_points_adjustment"] == "not run" and d["models"][0]["final_refinement"]["tie_rounds"] == 1')" = true
check "tie points: every image ($t_reg of $num_images)" test "$t_reg" -eq "$num_images"
check "tie points: points within 3 % of mapper's ($t_points vs $m_points)" \
  within "$t_points" "$m_points" 0.03
check "tie points: mean track length within 3 % of mapper's ($t_track vs $m_track)" \
  within "$t_track" "$m_track" 0.03
check "tie points: mean reprojection error <= mapper's + 0.02 px ($t_error vs $m_error)" \
  python3 -c "import sys; sys.exit(0 if $t_error <= $m_error + 0.02 else 1)"
check_centres "$work/tie_points/0" "$work/survey/truth" "$num_images" 0.3
t_rms=$centres_rms
read -r m_rms _ <<<"$(center_rms "$COLMAP" "$work/mapper/0" "$work/survey/truth")"
check "tie points: camera centres no farther from the truth than mapper's ($t_rms vs $m_rms m)" \
  python3 -c "import sys; sys.exit(0 if '$t_rms' != '-' and '$m_rms' != '-' and float('$t_rms') <= float('$m_rms') else 1)"

# COLMAP's refinement is there to give mapper's model: its cameras nearer
# mapper's than the tie-point schedule's (2026-12-23: 0.0007 against 0.0015
# model units; mapper from three other initial pairs 0.0001-0.0005).
mkdir -p "$work/mapper_txt"
"$COLMAP" model_converter --input_path "$work/mapper/0" --output_path "$work/mapper_txt" \
  --output_type TXT >/dev/null 2>&1
read -r c_to_m _ <<<"$(center_rms "$COLMAP" "$work/parallel/0" "$work/mapper_txt")"
read -r t_to_m _ <<<"$(center_rms "$COLMAP" "$work/tie_points/0" "$work/mapper_txt")"
check "COLMAP's refinement nearer mapper's model than the tie points' ($c_to_m vs $t_to_m units)" \
  python3 -c "import sys; sys.exit(0 if '$c_to_m' != '-' and '$t_to_m' != '-' and float('$c_to_m') < float('$t_to_m') else 1)"
finish
