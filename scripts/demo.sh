#!/usr/bin/env bash
# The main job, out of the box:
#   feature_extractor -> vlad_hnsw_matcher -> parallel_mapper
# With no argument it first renders a ~200-image five-camera oblique survey
# (tools/survey_simulator) and reports the result against its ground truth;
# with an image folder it runs the same pipeline on those images. Both
# commands write a quality report (HTML; the paths are printed at the end).
#
# usage: scripts/demo.sh [IMAGE_DIR]
# env:   WORK (output folder, default ./demo_output; must not exist or be
#        empty), CLUSTER_SIZE (80) and OVERLAP (20) for parallel_mapper,
#        STRIPS (5) and STATIONS (8) for the generated survey
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/tools/common.sh"
colmap=${COLMAP:-$root/build/colmap}
simulator=${SURVEY_SIMULATOR:-$root/build/tools/survey_simulator/survey_simulator}
work=${WORK:-$PWD/demo_output}
images=${1:-}
[[ -x "$colmap" ]] || { echo "ERROR: $colmap not found; run scripts/setup.sh first" >&2; exit 1; }
if [[ -e "$work" && -n "$(ls -A "$work")" ]]; then
  echo "ERROR: $work is not empty; set WORK to a new folder" >&2
  exit 1
fi
mkdir -p "$work"
declare -A seconds

# stage NAME COMMAND...: runs a stage with its output in WORK/NAME.log.
stage() {
  local name=$1; shift
  echo "[demo] $name ..." >&2
  local start=$SECONDS
  if ! "$@" >"$work/$name.log" 2>&1; then
    echo "ERROR: $name failed; see $work/$name.log" >&2
    tail -5 "$work/$name.log" >&2
    exit 1
  fi
  seconds[$name]=$((SECONDS - start))
}

truth=""
if [[ -z "$images" ]]; then
  stage simulate "$simulator" --output "$work/survey" --rig oblique \
    --strips "${STRIPS:-5}" --stations_per_strip "${STATIONS:-8}" --seed 1
  images=$work/survey/images
  truth=$work/survey
  # Five identical rig cameras; 2,000 features per image keep CPU matching of
  # the ~20 pairs per image within the demo's time on 2 cores.
  extractor_options=(--ImageReader.single_camera 1 --SiftExtraction.max_num_features 2000)
else
  [[ -d "$images" ]] || { echo "ERROR: $images is not a folder of images" >&2; exit 1; }
  extractor_options=()
fi
db=$work/database.db
stage feature_extractor "$colmap" feature_extractor --database_path "$db" \
  --image_path "$images" --SiftExtraction.use_gpu 0 "${extractor_options[@]}"
stage vlad_hnsw_matcher "$colmap" vlad_hnsw_matcher --database_path "$db" \
  --VladHnswMatching.match_list_path "$work/pairs.txt" \
  --VladHnswMatching.report_path "$work/matcher_report"
mkdir -p "$work/sparse"
stage parallel_mapper "$colmap" parallel_mapper --database_path "$db" --image_path "$images" \
  --output_path "$work/sparse" --ParallelMapping.max_cluster_size "${CLUSTER_SIZE:-80}" \
  --ParallelMapping.image_overlap "${OVERLAP:-20}"

num_images=$(sqlite3 "$db" "SELECT COUNT(*) FROM images;")
num_retrieved=$(wc -l <"$work/pairs.txt")
python3 "$root/tools/pair_metrics.py" matched "$db" >"$work/matched_pairs.txt"
num_matched=$(wc -l <"$work/matched_pairs.txt")
verified=$(sqlite3 "$db" "SELECT COUNT(*) FROM two_view_geometries WHERE rows >= 15;")
model=$(largest_model "$colmap" "$work/sparse")
echo
echo "== Report ($work) =="
echo "images:                 $num_images"
pairs_line="$num_matched ($num_retrieved retrieved, the rest by expansion), $verified verified"
if [[ -n "$truth" ]]; then
  read -r _ precision recall <<<"$(python3 "$root/tools/pair_metrics.py" score \
    "$work/matched_pairs.txt" "$truth/truth_pairs.txt")"
  echo "matched pairs:          $pairs_line; precision $precision, recall $recall against footprint overlap"
else
  echo "matched pairs:          $pairs_line"
fi
if [[ -z "$model" ]]; then
  echo "model:                  none reconstructed; see $work/parallel_mapper.log"
  exit 1
fi
"$colmap" model_analyzer --path "$model" >"$work/model_analyzer.log" 2>&1
read -r registered points track error <<<"$(python3 "$root/tools/model_stats.py" analyzer "$work/model_analyzer.log")"
echo "models:                 $(find "$work/sparse" -maxdepth 2 -name cameras.bin | wc -l) (largest: $model)"
echo "registered images:      $registered of $num_images"
echo "3D points:              $points (mean track length $track)"
echo "mean reprojection error: $error px"
if [[ -n "$truth" ]]; then
  read -r rms aligned <<<"$(center_rms "$colmap" "$model" "$truth/truth")"
  echo "camera-centre error:    $rms m RMS over $aligned images, after similarity alignment to the true poses"
fi
echo "quality reports:        $work/matcher_report/report.html"
echo "                        $work/sparse/report.html"
for name in simulate feature_extractor vlad_hnsw_matcher parallel_mapper; do
  [[ -n "${seconds[$name]:-}" ]] && printf 'time %-18s %5d s\n' "$name:" "${seconds[$name]}"
done
exit 0
