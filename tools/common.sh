# Shell helpers shared by the scripts and the end-to-end tests (sourced).

# aligned_stats COLMAP MODEL_DIR TRUTH_DIR COMMAND [ARGS...]: `model_stats.py
# COMMAND ALIGNED TRUTH ARGS` on MODEL_DIR after a similarity alignment to
# the true centres of the text model in TRUTH_DIR (colmap model_aligner,
# then as a text model); "- 0" if the alignment fails.
aligned_stats() {
  local colmap=$1 model=$2 truth=$3 command=$4 tmp
  local stats="python3 $(dirname "${BASH_SOURCE[0]}")/model_stats.py"
  shift 4
  tmp=$(mktemp -d)
  $stats centers "$truth/images.txt" >"$tmp/ref.txt"
  if "$colmap" model_aligner --input_path "$model" --output_path "$tmp" \
       --ref_images_path "$tmp/ref.txt" --ref_is_gps 0 --robust_alignment_max_error 5 >/dev/null 2>&1 &&
     "$colmap" model_converter --input_path "$tmp" --output_path "$tmp" \
       --output_type TXT >/dev/null 2>&1; then
    $stats "$command" "$tmp/images.txt" "$truth/images.txt" "$@"
  else
    echo "- 0"
  fi
  rm -rf "$tmp"
}

# center_rms COLMAP MODEL_DIR TRUTH_DIR: prints "rms count", the RMS
# camera-centre error (m) of MODEL_DIR aligned to the truth, over the images
# in both; "- 0" if the alignment fails.
center_rms() { aligned_stats "$1" "$2" "$3" rms; }

# center_rings COLMAP MODEL_DIR TRUTH_DIR [N]: the shape of that error
# (model_stats.py rings: RMS per axis, mean height error in N rings around
# the block's centre, a bowl or dome as a trend); "- 0" if the alignment fails.
center_rings() { aligned_stats "$1" "$2" "$3" rings "${4:-5}"; }

# num_registered COLMAP MODEL_DIR: the registered images of the model
# (model_analyzer), 0 if it cannot be read.
num_registered() {
  "$1" model_analyzer --path "$2" 2>&1 | grep -oP 'Registered images: \K[0-9]+' || echo 0
}

# largest_model COLMAP DIR: the model folder under DIR with the most
# registered images (empty if none).
largest_model() {
  local colmap=$1 best="" best_n=-1 n m
  for m in "$2"/*/; do
    [[ -f "$m/cameras.bin" ]] || continue
    n=$(num_registered "$colmap" "$m")
    if (( n > best_n )); then best=$m best_n=$n; fi
  done
  echo "$best"
}

# render_survey COLMAP SIMULATOR DIR DB MAX_FEATURES SIMULATOR_OPTIONS...:
# renders a survey into DIR/survey (images/, truth/, truth_pairs.txt) with
# tools/survey_simulator and extracts SIFT features into DB (CPU, one camera,
# at most MAX_FEATURES per image); the logs go to DIR.
render_survey() {
  local colmap=$1 simulator=$2 dir=$3 db=$4 features=$5
  shift 5
  "$simulator" --output "$dir/survey" "$@" >"$dir/simulator.log"
  "$colmap" feature_extractor --database_path "$db" --image_path "$dir/survey/images" \
    --SiftExtraction.use_gpu 0 --ImageReader.single_camera 1 \
    --SiftExtraction.max_num_features "$features" >"$dir/feature_extractor.log" 2>&1
}

# subset_db SOURCE_DB PAIRS DEST_DB: a copy of SOURCE_DB whose matches and
# two-view geometries are cut down to the pairs of image names in PAIRS (a
# match list), so that models of the two differ by the pairs alone (a pair's
# matches do not depend on the other pairs).
subset_db() {
  python3 - "$1" "$2" "$3" <<'PY'
import shutil, sqlite3, sys
src, pairs_path, dst = sys.argv[1:]
shutil.copy(src, dst)
con = sqlite3.connect(dst)
ids = dict((n, i) for i, n in con.execute("SELECT image_id, name FROM images"))
keep = set()
for line in open(pairs_path):
    a, b = line.split()
    i, j = sorted((ids[a], ids[b]))
    keep.add(i * 2147483647 + j)
con.execute("CREATE TEMP TABLE keep(pair_id INTEGER PRIMARY KEY)")
con.executemany("INSERT INTO keep VALUES (?)", ((k,) for k in keep))
for table in ("matches", "two_view_geometries"):
    con.execute(f"DELETE FROM {table} WHERE pair_id NOT IN (SELECT pair_id FROM keep)")
con.commit()
PY
}

# Helpers of the benchmark scripts: they use the caller's $work (output
# folder) and $db (the features-only database the runs copy).
# require_features_only: exits unless $db has no matches yet.
require_features_only() {
  if [[ "$(sqlite3 "$db" 'SELECT COUNT(*) FROM matches;')" != 0 ]]; then
    echo "error: $db already has matches; give a features-only database" >&2
    exit 1
  fi
}
# timed NAME COMMAND...: runs it, logs to WORK/NAME.log, records wall seconds
# and peak resident memory (KiB) in WORK/NAME.time.
timed() {
  local name=$1; shift
  /usr/bin/time -f "%e %M" -o "$work/$name.time" "$@" >"$work/$name.log" 2>&1
}
# seconds NAME: the wall seconds of run NAME, "-" when it did not run.
seconds() { if [[ -f "$work/$1.time" ]]; then cut -d' ' -f1 "$work/$1.time"; else echo -; fi; }
peak_mib() { echo $(( $(cut -d' ' -f2 "$work/$1.time") / 1024 )); }
# fresh_copy NAME [SOURCE_DB]: WORK/NAME.db, a new copy of SOURCE_DB ($db).
fresh_copy() { rm -f "$work/$1.db"*; cp "${2:-$db}" "$work/$1.db"; }
# ours_matcher NAME SOURCE_DB OPTIONS...: our whole vlad_hnsw_matcher ($ours)
# on a new copy of SOURCE_DB, timed; WORK/NAME.pairs: every pair it matched.
ours_matcher() {
  local name=$1 source=$2; shift 2
  fresh_copy "$name" "$source"
  timed "$name" "$ours" vlad_hnsw_matcher --database_path "$work/$name.db" "$@"
  python3 "$(dirname "${BASH_SOURCE[0]}")/pair_metrics.py" matched "$work/$name.db" \
    >"$work/$name.pairs"
}
# ours_retrieval NAME SOURCE_DB OPTIONS...: the same, retrieval only;
# WORK/NAME.pairs: the pairs it would match.
ours_retrieval() {
  local name=$1 source=$2; shift 2
  fresh_copy "$name" "$source"
  timed "$name" "$ours" vlad_hnsw_matcher --database_path "$work/$name.db" \
    --VladHnswMatching.retrieval_only 1 --VladHnswMatching.match_list_path "$work/$name.pairs" "$@"
}
