#!/usr/bin/env bash
# Threads in one process against MPI ranks on this machine, for both
# commands, on one generated survey: wall time, pairs verified, registered
# images, reprojection and camera-centre error; the bytes MPI moved and rank
# 0's busy share; then a projection, clearly a simulation, for P = 1, 4, 16,
# 64 ranks on this survey and on a 20,000-image one
# (scripts/project_distributed.py; method in docs/distributed.md).
#
# usage: scripts/bench_distributed.sh [WORKDIR]
# env:   STRIPS (20) STATIONS (50) SEED (21) FEATURES (1500): the survey
#        (the 1,000-image one of the mapping benchmark); CLUSTER_SIZE (500)
#        OVERLAP (50): parallel_mapper's defaults; BLOCK_SIZE (100); RANKS (2);
#        TARGET_IMAGES (20000) for the projection. A WORKDIR that already
#        holds db.db and survey/ is reused (no new rendering).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
strips=${STRIPS:-20} stations=${STATIONS:-50} seed=${SEED:-21}
features=${FEATURES:-1500} cluster_size=${CLUSTER_SIZE:-500} overlap=${OVERLAP:-50}
block_size=${BLOCK_SIZE:-100} ranks=${RANKS:-2} target=${TARGET_IMAGES:-20000}
colmap=${COLMAP_OURS:-$root/build/colmap}
simulator=$root/build/tools/survey_simulator/survey_simulator
source "$root/tools/common.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mkdir -p "$work"

if [[ ! -f $work/db.db ]]; then
  echo "[bench] rendering $strips x $stations images, $features features each" >&2
  "$simulator" --output "$work/survey" --strips "$strips" --stations_per_strip "$stations" \
    --seed "$seed" >"$work/simulator.log"
  "$colmap" feature_extractor --database_path "$work/db.db" --image_path "$work/survey/images" \
    --SiftExtraction.use_gpu 0 --ImageReader.single_camera 1 \
    --SiftExtraction.max_num_features "$features" >"$work/feature_extractor.log" 2>&1
fi
num_images=$(sqlite3 "$work/db.db" "SELECT COUNT(*) FROM images;")

for run in threads mpi; do rm -f "$work/$run.db"*; cp "$work/db.db" "$work/$run.db"; done
echo "[bench] vlad_hnsw_matcher, one process, $(nproc) threads" >&2
timed match_threads "$colmap" vlad_hnsw_matcher --database_path "$work/threads.db" \
  --VladHnswMatching.block_size "$block_size"
echo "[bench] vlad_hnsw_matcher, mpirun -np $ranks" >&2
timed match_mpi mpirun --oversubscribe -np "$ranks" "$colmap" vlad_hnsw_matcher \
  --database_path "$work/mpi.db" --VladHnswMatching.block_size "$block_size"

pm_args=(--image_path "$work/survey/images" --ParallelMapping.max_cluster_size "$cluster_size"
         --ParallelMapping.image_overlap "$overlap")
rm -rf "$work/sparse_threads" "$work/sparse_mpi"
echo "[bench] parallel_mapper, one process" >&2
timed map_threads "$colmap" parallel_mapper --database_path "$work/threads.db" "${pm_args[@]}" \
  --output_path "$work/sparse_threads"
echo "[bench] parallel_mapper, mpirun -np $ranks" >&2
timed map_mpi mpirun --oversubscribe -np "$ranks" "$colmap" parallel_mapper \
  --database_path "$work/threads.db" "${pm_args[@]}" --output_path "$work/sparse_mpi"

verified() { sqlite3 "$1" "SELECT COUNT(*) FROM two_view_geometries WHERE rows >= 15;"; }
common=$(comm -12 <(sqlite3 "$work/threads.db" "SELECT pair_id FROM two_view_geometries WHERE rows >= 15;" | LC_ALL=C sort) \
                  <(sqlite3 "$work/mpi.db" "SELECT pair_id FROM two_view_geometries WHERE rows >= 15;" | LC_ALL=C sort) | wc -l)
echo
echo "Survey: $num_images images ($strips x $stations, seed $seed, $features features), block size $block_size," \
     "cluster size $cluster_size + $overlap; $(nproc) cores; $ranks ranks x 1 thread vs 1 process x $(nproc) threads"
echo "Matcher (pairs matched by both: $(sqlite3 "$work/mpi.db" 'SELECT COUNT(*) FROM matches;'); verified by both: $common)"
printf '| %-22s | %9s | %9s | %8s |\n' run "time (s)" "peak MB" verified
for run in threads mpi; do
  read -r secs kb <"$work/match_$run.time"
  printf '| %-22s | %9s | %9s | %8s |\n' "$run" "$secs" "$((kb / 1024))" "$(verified "$work/$run.db")"
done
grep -h '^MPI: [0-9]* blocks' "$work/match_mpi.log" | sed 's/^/  /'
echo "parallel_mapper (on the one-process matches)"
printf '| %-22s | %9s | %10s | %10s | %10s |\n' run "time (s)" registered "error px" "centre RMS"
for run in threads mpi; do
  read -r secs _ <"$work/map_$run.time"
  m=$work/sparse_$run/0
  stats=$("$colmap" model_analyzer --path "$m" 2>&1 || true)
  reg=$(grep -oP 'Registered images: \K[0-9]+' <<<"$stats" || echo 0)
  err=$(grep -oP 'Mean reprojection error: \K[0-9.]+' <<<"$stats" || echo -)
  read -r rms _ <<<"$(center_rms "$colmap" "$m" "$work/survey/truth")"
  printf '| %-22s | %9s | %10s | %10s | %10s |\n' "$run" "$secs" "$reg" "$err" "$rms"
done
grep -h '^MPI: [0-9]* clusters' "$work/map_mpi.log" | sed 's/^/  /'
echo "  cluster models in the workspace: $(du -sb "$work"/sparse_mpi/workspace/cluster_* | awk '{s += $1; n++} END {printf "%.1f MB per cluster (%d clusters)", s / n / 1e6, n}')"
echo
python3 "$root/scripts/project_distributed.py" --matcher_log "$work/match_mpi.log" \
  --mapper_log "$work/map_mpi.log" --num_images "$num_images" --target_images "$target" \
  --cluster_size "$cluster_size"
