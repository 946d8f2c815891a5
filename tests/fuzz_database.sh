#!/usr/bin/env bash
# Runs tests/fuzz_database.py on a small matched survey database (6 images,
# 400 features each, so that a variant that passes every check still maps in
# seconds).
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$SURVEY_SIMULATOR" --output "$work/survey" --strips 2 --stations_per_strip 3 --seed 9 \
  --width 640 --height 480 >"$work/simulator.log"
"$COLMAP" feature_extractor --database_path "$work/db.db" --image_path "$work/survey/images" \
  --SiftExtraction.use_gpu 0 --SiftExtraction.max_num_features 400 \
  --ImageReader.single_camera 1 >"$work/fe.log" 2>&1
"$COLMAP" exhaustive_matcher --database_path "$work/db.db" --SiftMatching.use_gpu 0 >"$work/em.log" 2>&1
check "the valid database passes vlad_hnsw_matcher" \
  "$COLMAP" vlad_hnsw_matcher --database_path "$work/db.db" --SiftMatching.num_threads 1 \
  --VladHnswMatching.num_neighbors 5 --VladHnswMatching.fixed_num_neighbors 5 \
  >"$work/valid_matcher.log" 2>&1
check "the valid database passes parallel_mapper" \
  "$COLMAP" parallel_mapper --database_path "$work/db.db" --image_path "$work/survey/images" \
  --output_path "$work/valid_sparse" >"$work/valid_mapper.log" 2>&1
check "fuzz: no variant crashes or hangs" \
  python3 "$(dirname "$0")/fuzz_database.py" "$COLMAP" "$work/db.db" "$work/survey/images" \
  "$work/variants" --variants "${FUZZ_VARIANTS:-520}"
finish
