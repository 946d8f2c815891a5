#!/usr/bin/env bash
# The survey matrix (issue 40): each kind of survey users fly, rendered by
# tools/survey_simulator (plus the real sets of ../shared/datasets when
# present), matched exhaustively by stock COLMAP for the truth, then each
# method's pairs scored against it, from one run, in one table:
#   matched    pairs the method matched (ours: retrieved, expansion, top-up,
#              failed ones too; the others: the pairs they would match)
#   precision  share of them with >= 15 verified inliers under exhaustive
#              matching
#   strong-10  share of the union of each image's 10 partners with the most
#              exhaustive inliers that were matched
#   recall     share of all exhaustive pairs with >= 15 inliers matched
#   time       ours: the whole matcher (retrieval, matching, verification);
#              exhaustive_matcher: its whole run; vocab tree: building the
#              tree and retrieving (its matching is not run); spatial: its
#              rule on the priors (not timed)
#   mapped     stock mapper on the exhaustive database cut to the method's
#              pairs: registered images, against mapper on every pair
#
# usage: scripts/bench_pair_matrix.sh [WORKDIR]
# env: ROWS (all rows, or a list of row names), CACHE (the features and the
#      exhaustive truth of each row, kept between runs outside the
#      repository; default /var/cache/colmap_ext/pair_matrix), MAX_FEATURES
#      (4096, generated rows), MAP ("defaults priors_off": the methods whose
#      pairs stock mapper maps; "" for none), VOCAB_WORDS (16384),
#      COLMAP_STOCK (/usr/bin/colmap), COLMAP_OURS (build/colmap),
#      SURVEY_SIMULATOR (build/tools/survey_simulator/survey_simulator)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
stock=${COLMAP_STOCK:-/usr/bin/colmap}
ours=${COLMAP_OURS:-$root/build/colmap}
simulator=${SURVEY_SIMULATOR:-$root/build/tools/survey_simulator/survey_simulator}
cache=${CACHE:-/var/cache/colmap_ext/pair_matrix}
max_features=${MAX_FEATURES:-4096}
vocab_words=${VOCAB_WORDS:-16384}
to_map=${MAP-defaults priors_off}
metrics="python3 $root/tools/pair_metrics.py"
shared=$root/../shared/datasets
source "$root/tools/common.sh"
mkdir -p "$work" "$cache"

# The rows: NAME|SIMULATOR OPTIONS|POST (a change to the features database:
# none, nogps, outliers). Every generated row has 5 m GPS noise unless it
# says otherwise.
rows=(
  "nadir|--strips 5 --stations_per_strip 12 --gps_noise 5|none"
  "dense|--strips 6 --stations_per_strip 14 --forward_overlap 0.9 --side_overlap 0.8 --gps_noise 5|none"
  "sparse|--strips 6 --stations_per_strip 12 --forward_overlap 0.6 --side_overlap 0.3 --gps_noise 5|none"
  "corridor|--strips 1 --stations_per_strip 40 --gps_noise 5|none"
  "orbit|--pattern orbit --strips 1 --stations_per_strip 36 --orbit_radius 80 --altitude 60 --gps_noise 5|none"
  "relief|--strips 5 --stations_per_strip 12 --altitude 150 --relief 70 --gps_noise 5|none"
  "two_heights|--strips 4 --stations_per_strip 10 --altitude 80 --second_altitude 160 --gps_noise 5|none"
  "oblique_rig|--strips 2 --stations_per_strip 6 --rig oblique --gps_noise 5|none"
  "no_gps|--strips 5 --stations_per_strip 12 --gps_noise 5|nogps"
  "gps_outliers|--strips 5 --stations_per_strip 12 --gps_noise 5|outliers"
  "rtk|--strips 5 --stations_per_strip 12 --gps_noise 0.05|none"
  "real:brighton_beach|brighton_beach|none"
  "real:copr|copr|none"
)

# The cache key of a row: its options, the feature count, and the
# simulator's source (a change of the rendering changes the images).
row_key() {
  { echo "$1 $max_features"; cat "$root"/tools/survey_simulator/*.cc "$root"/tools/survey_simulator/*.h; } |
    sha256sum | cut -c1-16
}

# prepare_row NAME SIMOPTS: DIR with features.db, exhaustive.db, images and
# exhaustive.time, made once per key.
prepare_row() {
  local name=$1 options=$2 dir key
  if [[ $name == real:* ]]; then
    key=$(echo "$options real 8192" | sha256sum | cut -c1-16)
  else
    key=$(row_key "$options")
  fi
  dir=$cache/${name#real:}-$key
  if [[ ! -f "$dir/done" ]]; then
    echo "[matrix] $name: features and exhaustive truth into $dir" >&2
    rm -rf "$dir"; mkdir -p "$dir"
    if [[ $name == real:* ]]; then
      [[ -d "$shared/$options/images" ]] || { echo "skip"; return; }
      ln -s "$(cd "$shared/$options/images" && pwd)" "$dir/images"
      "$stock" feature_extractor --database_path "$dir/features.db" --image_path "$dir/images" \
        --SiftExtraction.use_gpu 0 --ImageReader.single_camera 1 >"$dir/features.log" 2>&1
    else
      # shellcheck disable=SC2086  # the options are words
      render_survey "$ours" "$simulator" "$dir" "$dir/features.db" "$max_features" $options
      ln -s survey/images "$dir/images"
    fi
    cp "$dir/features.db" "$dir/exhaustive.db"
    /usr/bin/time -f "%e %M" -o "$dir/exhaustive.time" "$stock" exhaustive_matcher \
      --database_path "$dir/exhaustive.db" --SiftMatching.use_gpu 0 >"$dir/exhaustive.log" 2>&1
    touch "$dir/done"
  fi
  echo "$dir"
}

# post_process POST DB: the row's change to a copy of the features.
post_process() {
  case $1 in
    nogps) sqlite3 "$2" "UPDATE images SET prior_tx = NULL, prior_ty = NULL, prior_tz = NULL;" ;;
    outliers)  # 5 % of the images (every 20th), 100-300 m off (~0.0009-0.0027 deg)
      sqlite3 "$2" "UPDATE images SET prior_tx = prior_tx + 0.0009 * (1 + image_id % 3),
                    prior_ty = prior_ty - 0.0009 * (1 + image_id % 2) WHERE image_id % 20 = 7;" ;;
  esac
}

# score NAME PAIRS_FILE EXHAUSTIVE_DB: "matched precision strong10 recall".
score() {
  local n p r10 all
  read -r n p r10 <<<"$($metrics strong "$2" "$3" 10)"
  read -r _ _ all <<<"$($metrics score "$2" "$work/row_truth.pairs")"
  echo "$n $p $r10 $all"
}

# mapped PAIRS_FILE EXHAUSTIVE_DB IMAGES NAME: images stock mapper registers
# on the exhaustive database cut to PAIRS_FILE (its largest model).
mapped() {
  local out=$work/map_$4
  subset_db "$2" "$1" "$out.db"
  rm -rf "$out"; mkdir -p "$out"
  "$stock" mapper --database_path "$out.db" --image_path "$3" --output_path "$out" \
    >"$out.log" 2>&1 || true
  local model; model=$(largest_model "$stock" "$out")
  if [[ -z "$model" ]]; then echo 0; else num_registered "$stock" "$model"; fi
}

ours_paper=(--VladHnswMatching.index_type hnsw --VladHnswMatching.pca_dim 0
            --VladHnswMatching.use_priors off --VladHnswMatching.transitive_iterations 0
            --VladHnswMatching.pretest_retrieved 0 --VladHnswMatching.topup_min_partners 0)

table=$work/matrix.md
{
  echo "| survey | images | method | matched | precision | strong-10 | recall | time (s) | mapped |"
  echo "|---|---|---|---|---|---|---|---|---|"
} >"$table"
for entry in "${rows[@]}"; do
  IFS='|' read -r name options post <<<"$entry"
  if [[ -n "${ROWS:-}" && " $ROWS " != *" $name "* ]]; then continue; fi
  dir=$(prepare_row "$name" "$options")
  [[ "$dir" == skip ]] && { echo "[matrix] $name: no data, skipped" >&2; continue; }
  exhaustive=$dir/exhaustive.db
  db=$work/row_features.db
  cp "$dir/features.db" "$db"
  post_process "$post" "$db"
  num_images=$(sqlite3 "$db" 'SELECT COUNT(*) FROM images;')
  $metrics truth "$exhaustive" >"$work/row_truth.pairs"
  $metrics truth "$exhaustive" 0 >"$work/exhaustive.pairs"
  echo "[matrix] $name ($num_images images)" >&2
  ours_matcher defaults "$db"
  ours_matcher priors_off "$db" --VladHnswMatching.use_priors off
  ours_matcher paper "$db" "${ours_paper[@]}"
  fresh_copy vocab "$db"
  timed vocab_builder "$stock" vocab_tree_builder --database_path "$work/vocab.db" \
    --vocab_tree_path "$work/tree.bin" --num_visual_words "$vocab_words"
  timed vocab "$stock" vocab_tree_retriever --database_path "$work/vocab.db" \
    --vocab_tree_path "$work/tree.bin" --num_images 31
  $metrics retriever "$work/vocab.log" 30 >"$work/vocab.pairs"
  vocab_seconds=$(python3 -c "print(f'{$(seconds vocab_builder) + $(seconds vocab):.1f}')")
  methods="exhaustive defaults priors_off paper vocab"
  if [[ $post != nogps ]]; then
    $metrics spatial "$db" >"$work/spatial.pairs"
    methods="$methods spatial"
  fi
  declare -A registered=()
  if [[ -n "$to_map" ]]; then
    registered[exhaustive]=$(mapped "$work/exhaustive.pairs" "$exhaustive" "$dir/images" exhaustive)
    for m in $to_map; do
      registered[$m]=$(mapped "$work/$m.pairs" "$exhaustive" "$dir/images" "$m")
    done
  fi
  for m in $methods; do
    case $m in
      exhaustive) label="exhaustive_matcher"; t=$(cut -d' ' -f1 "$dir/exhaustive.time") ;;
      defaults) label="ours, defaults"; t=$(seconds defaults) ;;
      priors_off) label="ours, use_priors off"; t=$(seconds priors_off) ;;
      paper) label="ours, the paper's configuration"; t=$(seconds paper) ;;
      vocab) label="vocab tree top 30 ($vocab_words words)"; t=$vocab_seconds ;;
      spatial) label="spatial_matcher's rule (50 within 100 m)"; t="-" ;;
    esac
    read -r n p r10 all <<<"$(score "$m" "$work/$m.pairs" "$exhaustive")"
    reg="-"
    [[ -n "${registered[$m]:-}" ]] && reg="${registered[$m]} / ${registered[exhaustive]}"
    echo "| $name | $num_images | $label | $n | $p | $r10 | $all | $t | $reg |" | tee -a "$table"
  done
  unset registered
done
echo
echo "Matrix ($(date -u +%F), MAX_FEATURES $max_features, $(nproc) cores):"
cat "$table"
