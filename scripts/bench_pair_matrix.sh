#!/usr/bin/env bash
# The survey matrix (issue 40): each kind of survey users fly, rendered by
# tools/survey_simulator (plus the real sets of ../shared/datasets when
# present), every pair matched for the truth, then each method's pairs
# scored against it, from one run, in one table:
#   matched    pairs the method matched (ours: every pair in the matches
#              table, retrieved, expansion and top-up, failed ones too; the
#              others: the pairs they would match)
#   precision  share of them with >= 15 verified inliers in the truth
#   strong-10  share of the union of each image's 10 partners with the most
#              inliers in the truth that were matched
#   recall     share of all pairs with >= 15 inliers in the truth matched
#   time (s)   ours: the whole matcher (retrieval, matching, verification);
#              every pair: our exact matcher on all pairs (the truth: the
#              matches of COLMAP's brute-force matcher, verified by COLMAP),
#              or stock exhaustive_matcher's run with STOCK_EXHAUSTIVE=1
#              (about ten times longer); vocab tree: its retrieval
#              (vocab_tree_retriever) with one tree trained once on the first
#              row's features, as a user takes a tree trained elsewhere;
#              spatial: its rule on the priors, not timed
#   mapped     stock mapper on the truth cut to the method's pairs:
#              registered images, against mapper on every pair
#
# usage: scripts/bench_pair_matrix.sh [WORKDIR]
# env: ROWS (all rows, or a list of row names), CACHE (the features and the
#      truth of each row, kept between runs outside the repository; default
#      /var/cache/colmap_ext/pair_matrix), MAX_FEATURES (4096, generated
#      rows), STOCK_EXHAUSTIVE (0; 1 also times stock exhaustive_matcher on
#      each row, once per cache entry, cached ones too), MAP ("defaults": the methods whose
#      pairs stock mapper maps, of defaults priors_off paper vocab spatial;
#      "" for none), VOCAB_WORDS (16384), COLMAP_STOCK (/usr/bin/colmap),
#      VARIANTS ("NAME OPTIONS...;..." our matcher with other options, a
#      method each), COLMAP_OURS (build/colmap), SURVEY_SIMULATOR
#      (build/tools/survey_simulator/survey_simulator), ROWSET ("full", or
#      "small": the matrix's smallest rows, 16-24 images, no real sets),
#      METHODS ("defaults priors_off paper vocab": ours with the defaults,
#      use_priors off, the paper's configuration, the vocabulary tree),
#      CHECK_TARGETS (0; 1: exit 1 unless on every row the defaults reach
#      issue 40's targets: precision >= 0.95 and strong-10 >= 0.99 with GPS
#      (half of the images with a prior), 0.90 / 0.98 without, no more
#      matched pairs than use_priors off, strong-10 >= use_priors off's, mapper
#      registering on their pairs what it registers on every pair, and on
#      rows of 100 images or more where stock exhaustive_matcher was timed,
#      the whole matcher <= 0.1x its time),
#      PREPARE_ONLY (0; 1: only make the rows' features and truth, and print
#      "NAME DIR POST" for each, for scripts/bench_mapping_matrix.sh)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
stock=${COLMAP_STOCK:-/usr/bin/colmap}
ours=${COLMAP_OURS:-$root/build/colmap}
simulator=${SURVEY_SIMULATOR:-$root/build/tools/survey_simulator/survey_simulator}
cache=${CACHE:-/var/cache/colmap_ext/pair_matrix}
max_features=${MAX_FEATURES:-4096}
vocab_words=${VOCAB_WORDS:-16384}
to_map=${MAP-defaults}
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
  "nadir_120|--strips 8 --stations_per_strip 15 --gps_noise 5|none"
  "real:brighton_beach|brighton_beach|none"
  "real:copr|copr|none"
)

if [[ "${ROWSET:-full}" == small ]]; then
  rows=(
    "small_nadir|--strips 3 --stations_per_strip 6 --gps_noise 5|none"
    "small_no_gps|--strips 3 --stations_per_strip 6 --gps_noise 5|nogps"
    "small_two_heights|--strips 4 --stations_per_strip 4 --altitude 80 --second_altitude 160 --gps_noise 5|none"
    "small_orbit|--pattern orbit --strips 1 --stations_per_strip 24 --orbit_radius 80 --altitude 60 --gps_noise 5|none"
  )
fi
methods_asked=${METHODS:-defaults priors_off paper vocab}

# The cache key of a row: its options, the feature count, and the
# simulator's source (a change of the rendering changes the images).
row_key() {
  { echo "$1 $max_features"
    find "$root/tools/survey_simulator" \( -name '*.cc' -o -name '*.h' \) ! -name '*_test.cc' |
      LC_ALL=C sort | xargs cat; } | sha256sum | cut -c1-16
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
  # By key alone: rows that differ only in their POST share one truth.
  dir=$cache/$key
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
    # Every pair, matched by our exact matcher (the matches of COLMAP's
    # brute-force matcher, colmap_ext/matching/exact_matcher_test.cc) and verified by
    # COLMAP: the truth at a tenth of exhaustive_matcher's time.
    local n; n=$(sqlite3 "$dir/features.db" 'SELECT COUNT(*) FROM images;')
    /usr/bin/time -f "%e %M" -o "$dir/exhaustive.time" "$ours" vlad_hnsw_matcher \
      --database_path "$dir/exhaustive.db" "${every_pair[@]}" \
      --VladHnswMatching.fixed_num_neighbors $((n - 1)) --VladHnswMatching.num_neighbors $((n - 1)) \
      >"$dir/exhaustive.log" 2>&1
    touch "$dir/done"
  fi
  # Stock exhaustive_matcher, timed once per cache entry (also on an entry
  # made without it); written complete or not at all.
  if [[ "${STOCK_EXHAUSTIVE:-0}" == 1 && ! -f "$dir/stock_exhaustive.time" ]]; then
    echo "[matrix] $name: stock exhaustive_matcher (timed)" >&2
    cp "$dir/features.db" "$dir/stock_exhaustive.db"
    /usr/bin/time -f "%e %M" -o "$dir/stock_exhaustive.time.tmp" "$stock" exhaustive_matcher \
      --database_path "$dir/stock_exhaustive.db" --SiftMatching.use_gpu 0 \
      >"$dir/stock_exhaustive.log" 2>&1
    mv "$dir/stock_exhaustive.time.tmp" "$dir/stock_exhaustive.time"
  fi
  echo "$dir"
}

# vocab_tree DB: the vocabulary tree every row retrieves with, as a user
# takes one trained on other images: trained once (the first row's
# features) and kept in the cache.
vocab_tree() {
  local tree=$cache/tree-$vocab_words.bin
  if [[ ! -f "$tree" ]]; then
    echo "[matrix] training the $vocab_words-word vocabulary tree once" >&2
    "$stock" vocab_tree_builder --database_path "$1" --vocab_tree_path "$tree.tmp" \
      --num_visual_words "$vocab_words" >"$work/vocab_builder.log" 2>&1
    mv "$tree.tmp" "$tree"
  fi
  echo "$tree"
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

every_pair=(--VladHnswMatching.selection fixed --VladHnswMatching.use_priors off
            --VladHnswMatching.expansion_rounds 0 --VladHnswMatching.pretest_retrieved 0
            --VladHnswMatching.topup_min_partners 0)
ours_paper=(--VladHnswMatching.index_type hnsw --VladHnswMatching.pca_dim 0
            --VladHnswMatching.use_priors off --VladHnswMatching.expansion_rounds 0
            --VladHnswMatching.pretest_retrieved 0 --VladHnswMatching.topup_min_partners 0)

if [[ "${PREPARE_ONLY:-0}" == 1 ]]; then
  for entry in "${rows[@]}"; do
    IFS='|' read -r name options post <<<"$entry"
    if [[ -n "${ROWS:-}" && " $ROWS " != *" $name "* ]]; then continue; fi
    dir=$(prepare_row "$name" "$options")
    [[ "$dir" == skip ]] || echo "$name $dir $post"
  done
  exit 0
fi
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
  methods="exhaustive $methods_asked"
  ours_matcher defaults "$db"
  ours_matcher priors_off "$db" --VladHnswMatching.use_priors off
  if [[ " $methods " == *" paper "* ]]; then ours_matcher paper "$db" "${ours_paper[@]}"; fi
  if [[ " $methods " == *" vocab "* ]]; then
    fresh_copy vocab "$db"
    timed vocab "$stock" vocab_tree_retriever --database_path "$work/vocab.db" \
      --vocab_tree_path "$(vocab_tree "$db")" --num_images 31
    $metrics retriever "$work/vocab.log" 30 >"$work/vocab.pairs"
    vocab_seconds=$(seconds vocab)
  fi
  # VARIANTS: "NAME OPTIONS...;NAME OPTIONS..." -- our whole matcher with
  # other options, one more method each.
  IFS=';' read -r -a variants <<<"${VARIANTS:-}"
  for variant in "${variants[@]}"; do
    read -r -a words <<<"$variant"
    [[ ${#words[@]} -gt 0 ]] || continue
    ours_matcher "${words[0]}" "$db" "${words[@]:1}"
    methods="$methods ${words[0]}"
  done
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
      exhaustive)
        if [[ -f "$dir/stock_exhaustive.time" ]]; then
          label="exhaustive_matcher"; t=$(cut -d' ' -f1 "$dir/stock_exhaustive.time")
        else
          label="every pair (ours exact)"; t=$(cut -d' ' -f1 "$dir/exhaustive.time")
        fi ;;
      defaults) label="ours, defaults"; t=$(seconds defaults) ;;
      priors_off) label="ours, use_priors off"; t=$(seconds priors_off) ;;
      paper) label="ours, the paper's configuration"; t=$(seconds paper) ;;
      vocab) label="vocab tree top 30 (one $vocab_words-word tree)"; t=$vocab_seconds ;;
      spatial) label="spatial_matcher's rule (50 within 100 m)"; t="-" ;;
      *) label="ours, $m"; t=$(seconds "$m") ;;
    esac
    read -r n p r10 all <<<"$(score "$m" "$work/$m.pairs" "$exhaustive")"
    reg="-"
    [[ -n "${registered[$m]:-}" ]] && reg="${registered[$m]} / ${registered[exhaustive]}"
    echo "| $name | $num_images | $label | $n | $p | $r10 | $all | $t | $reg |" | tee -a "$table"
    case $m in
      defaults) defaults_row=("$p" "$r10" "${registered[defaults]:-}" "${registered[exhaustive]:-}" "$t" "$n") ;;
      priors_off) off_r10=$r10; off_n=$n ;;
    esac
  done
  unset registered
  if [[ "${CHECK_TARGETS:-0}" == 1 ]]; then
    # With GPS: at least half of the images have a prior (as use_priors
    # auto decides); a real set may have none (copr).
    with_gps=$(sqlite3 "$db" 'SELECT 2 * SUM(prior_tx IS NOT NULL) >= COUNT(*) FROM images;')
    read -r min_p min_r10 <<<"$([[ $with_gps == 1 ]] && echo "0.95 0.99" || echo "0.90 0.98")"
    # The time target, where stock exhaustive_matcher was timed: the whole
    # matcher <= 0.1x its time on rows of 100 images or more.
    if [[ -f "$dir/stock_exhaustive.time" && $num_images -ge 100 ]]; then
      stock_seconds=$(cut -d' ' -f1 "$dir/stock_exhaustive.time")
      if python3 -c "import sys; sys.exit(not float(sys.argv[1]) <= 0.1 * float(sys.argv[2]))" \
           "${defaults_row[4]}" "$stock_seconds"; then
        echo "[matrix] $name: time target met (${defaults_row[4]} s <= 0.1 x exhaustive_matcher's $stock_seconds s)" >&2
      else
        echo "[matrix] $name: TIME TARGET MISSED (${defaults_row[4]} s > 0.1 x exhaustive_matcher's $stock_seconds s)" >&2
        missed=$((${missed:-0} + 1))
      fi
    fi
    if python3 -c "import sys; p, r, off, n, off_n = map(float, sys.argv[1:6]); sys.exit(not (p >= $min_p and r >= $min_r10 and r >= off and n <= off_n))" \
         "${defaults_row[0]}" "${defaults_row[1]}" "$off_r10" "${defaults_row[5]}" "$off_n" &&
       [[ -z "$to_map" || "${defaults_row[2]}" == "${defaults_row[3]}" ]]; then
      echo "[matrix] $name: targets met (precision ${defaults_row[0]} >= $min_p, strong-10 ${defaults_row[1]} >= $min_r10 and >= use_priors off's $off_r10, ${defaults_row[5]} pairs <= its $off_n, mapped ${defaults_row[2]:--} / ${defaults_row[3]:--})" >&2
    else
      echo "[matrix] $name: TARGETS MISSED (precision ${defaults_row[0]} >= $min_p, strong-10 ${defaults_row[1]} >= $min_r10 and >= use_priors off's $off_r10, ${defaults_row[5]} pairs <= its $off_n, mapped ${defaults_row[2]:--} / ${defaults_row[3]:--})" >&2
      missed=$((${missed:-0} + 1))
    fi
  fi
done
echo
echo "Matrix ($(date -u +%F), MAX_FEATURES $max_features, $(nproc) cores):"
cat "$table"
if [[ "${CHECK_TARGETS:-0}" == 1 && "${missed:-0}" -gt 0 ]]; then
  echo "targets missed on ${missed} row(s)" >&2
  exit 1
fi
