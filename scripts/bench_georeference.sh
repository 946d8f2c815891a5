#!/usr/bin/env bash
# Georeferencing benchmark (issue 43): on one generated survey with verified
# matches, its GPS priors rewritten for each case, parallel_mapper with the
# priors (georeference auto) against today's parallel_mapper (georeference
# off), stock mapper, and stock mapper followed by model_aligner to the same
# priors (robust, WGS84 earth-centred); from one run, one table.
#
# usage: scripts/bench_georeference.sh DATABASE IMAGES TRUTH_DIR [WORKDIR]
#   TRUTH_DIR: the survey simulator's truth/ (text model of the true poses,
#   east-north-up metres about its default WGS84 origin).
# env: CASES (default "gps5 rtk outliers drift"):
#        gps5      5 m per axis (consumer GPS)
#        rtk       0.05 m east / north, 0.1 m height
#        outliers  gps5, and 5 % of the priors 100 m off
#        drift     gps5, and the heights off by a slow drift of up to 40 m
#      METHODS (default "ours ours_off mapper"; mapper also gives the
#      mapper + model_aligner row), COLMAP_STOCK (/usr/bin/colmap),
#      COLMAP_OURS (build/colmap), GEOREFERENCE_TOOL, CLUSTER_SIZE (500),
#      OVERLAP (50).
# Columns: registered images, points, mean reprojection error (px), camera
# centres' RMS distance to the truth with no alignment (m; "-" for a model in
# an arbitrary frame), after the best similarity to the truth (m), and the
# priors rejected (ours).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
db=${1:?usage: bench_georeference.sh DATABASE IMAGES TRUTH_DIR [WORKDIR]}
images=${2:?usage}
truth=${3:?usage}
work=${4:-$(mktemp -d)}
stock=${COLMAP_STOCK:-/usr/bin/colmap}
ours=${COLMAP_OURS:-$root/build/colmap}
tool=${GEOREFERENCE_TOOL:-$root/build/tools/georeference_tool}
cases=${CASES:-gps5 rtk outliers drift}
methods=${METHODS:-ours ours_off mapper}
source "$root/tools/common.sh"
mkdir -p "$work"

priors_args() {
  case $1 in
    gps5) echo "--noise 5 --height_noise 5" ;;
    rtk) echo "--noise 0.05 --height_noise 0.1" ;;
    outliers) echo "--noise 5 --height_noise 5 --outlier_share 0.05" ;;
    drift) echo "--noise 5 --height_noise 5 --height_drift 40" ;;
    *) echo "unknown case $1 (gps5, rtk, outliers, drift)" >&2; exit 2 ;;
  esac
}
prior_std_args() {
  [[ $1 == rtk ]] && echo "--ParallelMapping.prior_position_std 0.05 --ParallelMapping.prior_height_std 0.1"
  return 0
}

# row NAME MODEL_DIR UNALIGNED_FRAME(enu|ecef|-) REJECTED: one line of the table.
row() {
  local name=$1 model=$2 frame=$3 rejected=$4 unaligned="-" aligned stats
  if [[ ! -d $model ]]; then printf '%-26s %8s failed\n' "$name" "$(seconds "$name")"; return; fi
  stats=$("$stock" model_analyzer --path "$model" 2>&1 |
          python3 "$root/tools/model_stats.py" analyzer /dev/stdin | cut -d' ' -f1,2,4)
  read -r aligned _ <<<"$(center_rms "$stock" "$model" "$truth")"
  if [[ $frame != - ]]; then
    unaligned=$("$tool" check --model "$model" --truth "$truth" --frame "$frame" | cut -d' ' -f2-4)
  fi
  printf '%-26s %8s %s | unaligned %s | aligned %s | rejected %s\n' "$name" "$(seconds "$name")" \
    "$stats" "$unaligned" "$aligned" "$rejected"
}

echo "[bench] $(date -u +%F) database $db, cases: $cases; methods: $methods" >&2
results=()
for c in $cases; do
  fresh_copy "$c"
  # shellcheck disable=SC2046
  "$tool" write_priors --database_path "$work/$c.db" --truth "$truth" $(priors_args "$c") >&2
  for m in $methods; do
    out=$work/$c-$m
    rm -rf "$out"
    case $m in
      ours|ours_off)
        geo=auto; [[ $m == ours_off ]] && geo=off
        # shellcheck disable=SC2046
        timed "$c-$m" "$ours" parallel_mapper --database_path "$work/$c.db" --image_path "$images" \
          --output_path "$out" --ParallelMapping.georeference "$geo" \
          --ParallelMapping.max_cluster_size "${CLUSTER_SIZE:-500}" \
          --ParallelMapping.image_overlap "${OVERLAP:-50}" $(prior_std_args "$c") || true
        model=$(largest_model "$stock" "$out" || true)
        rejected=$(python3 -c 'import json,sys
d=json.load(open(sys.argv[1])); p=d["models"][0].get("priors")
print("%d/%d" % (p["rejected"], p["with_prior"]) if p else "-")' "$out/summary.json" 2>/dev/null || echo -)
        results+=("$(row "$c-$m" "${model:-$out/missing}" "$([[ $m == ours ]] && echo enu || echo -)" "$rejected")")
        ;;
      mapper)
        mkdir -p "$out"
        timed "$c-$m" "$stock" mapper --database_path "$work/$c.db" --image_path "$images" \
          --output_path "$out" || true
        model=$(largest_model "$stock" "$out" || true)
        results+=("$(row "$c-mapper" "${model:-$out/missing}" - -)")
        if [[ -n ${model:-} ]]; then
          mkdir -p "$out-aligned"
          timed "$c-mapper_aligner" "$stock" model_aligner --input_path "$model" \
            --output_path "$out-aligned" --database_path "$work/$c.db" --ref_is_gps 1 \
            --alignment_type ecef --robust_alignment 1 --robust_alignment_max_error 15 || true
          results+=("$(row "$c-mapper_aligner" "$out-aligned" ecef -)")
        fi
        ;;
      *) echo "unknown method $m (ours, ours_off, mapper)" >&2; exit 2 ;;
    esac
  done
done
echo "run (case-method)           seconds registered points error_px | unaligned rms rms_en rms_h (m) | aligned rms (m) | priors rejected"
printf '%s\n' "${results[@]}"
