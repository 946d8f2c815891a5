#!/usr/bin/env bash
# Scaling of vlad_hnsw_matcher's retrieval (retrieval-only mode) on generated
# feature databases of growing size (tools/synthetic_database: nadir
# lawn-mower survey, 80 % forward / 70 % side overlap, F features per image),
# with COLMAP 3.8's vocab_tree_retriever side by side for the sizes up to
# VOCAB_MAX_IMAGES, each run capped at VOCAB_TIME_LIMIT seconds. Prints per
# stage times, ms per image, peak memory, precision and recall against the
# generated truth (footprints overlapping by >= 20 %).
#
# usage: scripts/bench_scaling.sh [WORKDIR]
# env:   SIZES (default "1000 2000 5000 10000 20000"), FEATURES (2000),
#        VOCAB_MAX_IMAGES (1000), VOCAB_TIME_LIMIT (1800), VOCAB_WORDS (16384),
#        KEEP_DATABASES=1 keeps the generated databases, OURS_OPTIONS extra
#        vlad_hnsw_matcher options (e.g. "--VladHnswMatching.pca_dim 256"),
#        POSITION_NOISE=M gives every image a GPS prior with M metres of error
#        (databases survey_N_gpsM.db), so that the priors gate the pairs
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
sizes=${SIZES:-1000 2000 5000 10000 20000}
features=${FEATURES:-2000}
vocab_max=${VOCAB_MAX_IMAGES:-1000}
vocab_limit=${VOCAB_TIME_LIMIT:-1800}
vocab_words=${VOCAB_WORDS:-16384}
ours=${COLMAP_OURS:-$root/build/colmap}
stock=${COLMAP_STOCK:-/usr/bin/colmap}
generator=$root/build/tools/synthetic_database
metrics="python3 $root/tools/pair_metrics.py"
mkdir -p "$work"

echo "Machine: $(nproc) cores, $(free -g | awk '/Mem:/ {print $2}') GiB, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "Features per image: $features"
generator_args=()
suffix=
if [[ -n "${POSITION_NOISE:-}" ]]; then
  generator_args=(--position_noise "$POSITION_NOISE")
  suffix=_gps$POSITION_NOISE
  echo "GPS priors: $POSITION_NOISE m of error per axis"
fi
printf '| %6s | %8s | %9s | %8s | %8s | %8s | %8s | %9s | %8s | %7s | %6s | %s |\n' \
  images "gen (s)" "total (s)" "read (s)" "codebook" "VLAD (s)" "index+ret" "ms/image" "peak MiB" "prec." recall "vocab_tree_retriever (s, prec., recall)"
for n in $sizes; do
  db=$work/survey_$n$suffix.db
  if [[ ! -f "$db" ]]; then
    /usr/bin/time -f "%e" -o "$work/gen_$n$suffix.time" "$generator" --database_path "$db" \
      --truth_pairs "$work/truth_$n.pairs" --num_images "$n" --num_features "$features" \
      "${generator_args[@]}" >/dev/null
  fi
  /usr/bin/time -f "%e %M" -o "$work/ours_$n$suffix.time" "$ours" vlad_hnsw_matcher \
    --database_path "$db" --VladHnswMatching.retrieval_only 1 \
    --VladHnswMatching.match_list_path "$work/ours_$n$suffix.pairs" ${OURS_OPTIONS:-} >"$work/ours_$n$suffix.log" 2>&1
  read -r total peak_kb <"$work/ours_$n$suffix.time"
  line=$(grep '^Elapsed: read' "$work/ours_$n$suffix.log")
  stage() { echo "$line" | grep -oP "$1 \K[0-9.]+"; }
  read -r count p r <<<"$($metrics score "$work/ours_$n$suffix.pairs" "$work/truth_$n.pairs")"
  index_ret=$(python3 -c "print(f'{$(stage index) + $(stage retrieval):.2f}')")
  ms=$(python3 -c "print(f'{1000 * $total / $n:.1f}')")
  vocab="-"
  if (( n <= vocab_max )); then
    if timeout "$vocab_limit" "$stock" vocab_tree_builder --database_path "$db" \
         --vocab_tree_path "$work/tree_$n$suffix.bin" --num_visual_words "$vocab_words" \
         --max_num_images 200 >"$work/vocab_builder_$n$suffix.log" 2>&1 &&
       /usr/bin/time -f "%e" -o "$work/vocab_$n$suffix.time" timeout "$vocab_limit" "$stock" \
         vocab_tree_retriever --database_path "$db" --vocab_tree_path "$work/tree_$n$suffix.bin" \
         --num_images 31 >"$work/vocab_$n$suffix.log" 2>&1; then
      # The vocabulary tree at our pair budget: top-K with K = our pairs / images, rounded up.
      k=$(( (count + n - 1) / n ))
      $metrics retriever "$work/vocab_$n$suffix.log" "$k" >"$work/vocab_$n$suffix.pairs"
      read -r _ vp vr <<<"$($metrics score "$work/vocab_$n$suffix.pairs" "$work/truth_$n.pairs")"
      vocab="$(cat "$work/vocab_$n$suffix.time"), top-$k: $vp, $vr"
    else
      vocab="> ${vocab_limit} s (not finished)"
    fi
  fi
  printf '| %6s | %8s | %9s | %8s | %8s | %8s | %8s | %9s | %8s | %7s | %6s | %s |\n' \
    "$n" "$(cat "$work/gen_$n$suffix.time" 2>/dev/null || echo -)" "$total" "$(stage read)" \
    "$(stage codebook)" "$(stage VLAD)" "$index_ret" "$ms" "$((peak_kb / 1024))" "$p" "$r" "$vocab"
  [[ -n "${KEEP_DATABASES:-}" ]] || rm -f "$db" "$db-wal" "$db-shm"
done
