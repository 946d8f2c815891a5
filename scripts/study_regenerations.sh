#!/usr/bin/env bash
# Mapper against parallel_mapper over several generations of one survey
# plan (issue 12): a flat generated block holds its bowl so weakly that one
# generation's centres-to-the-truth says little (docs/benchmarks.md, Mapper
# against ours at 1,000 images). For each seed: render the survey
# (tools/survey_simulator), extract SIFT features, match with our defaults,
# then scripts/bench_mapping.sh with the truth (mapper and parallel_mapper,
# nothing else); last, one table of both sides' centres to the truth per
# seed, with the mean, the median and how often ours is the nearer.
#
# usage: scripts/study_regenerations.sh [WORKDIR]
# env:   SEEDS ("41 42 43 44 45"), STRIPS (10) STATIONS (30) FEATURES (1500):
#        the survey (the 300-image one of the mapping benchmark);
#        CLUSTER_SIZE (100) OVERLAP (12): parallel_mapper, forcing >= 3
#        clusters; VARIANT_ARGS: one more parallel_mapper run per seed with
#        these options (bench_mapping.sh's parallel_variant). A seed whose
#        WORKDIR/seed_S/db.db exists is not rendered or matched again, and
#        one whose bench.txt exists is not mapped again.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
seeds=${SEEDS:-41 42 43 44 45}
strips=${STRIPS:-10} stations=${STATIONS:-30} features=${FEATURES:-1500}
colmap=${COLMAP_OURS:-$root/build/colmap}
simulator=$root/build/tools/survey_simulator/survey_simulator
source "$root/tools/common.sh"
mkdir -p "$work"

for seed in $seeds; do
  dir=$work/seed_$seed
  mkdir -p "$dir"
  if [[ ! -f $dir/db.db ]]; then
    echo "[study] seed $seed: rendering $strips x $stations images" >&2
    rm -rf "$dir/survey" "$dir/db.tmp"*
    render_survey "$colmap" "$simulator" "$dir" "$dir/db.tmp" "$features" \
      --strips "$strips" --stations_per_strip "$stations" --seed "$seed"
    echo "[study] seed $seed: vlad_hnsw_matcher (defaults)" >&2
    "$colmap" vlad_hnsw_matcher --database_path "$dir/db.tmp" >"$dir/matcher.log" 2>&1
    mv "$dir/db.tmp" "$dir/db.db"
  fi
  if [[ ! -f $dir/bench.txt ]]; then
    echo "[study] seed $seed: mapper and parallel_mapper" >&2
    SKIP_NOBA=1 SKIP_HIERARCHICAL=1 CLUSTER_SIZE=${CLUSTER_SIZE:-100} OVERLAP=${OVERLAP:-12} \
      bash "$root/scripts/bench_mapping.sh" "$dir/db.db" "$dir/survey/images" \
      "$dir/survey/truth" "$dir/runs" >"$dir/bench.tmp"
    mv "$dir/bench.tmp" "$dir/bench.txt"
  fi
done

echo
echo "Survey: $strips x $stations images, $features features, our default pairs;" \
     "parallel_mapper clusters ${CLUSTER_SIZE:-100} / ${OVERLAP:-12}"
python3 - "$work" $seeds <<'EOF'
import statistics, sys
work, seeds = sys.argv[1], sys.argv[2:]
runs = ("mapper", "parallel", "parallel_variant")
table = {}
for seed in seeds:
    for line in open(f"{work}/seed_{seed}/bench.txt"):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 8 and cells[0] in runs:
            # method, time, models, registered, points, track, error, centres
            table[seed, cells[0]] = cells
present = [r for r in runs if any((s, r) in table for s in seeds)]
print("| seed | " + " | ".join(f"{r}: time (s) | {r}: centres (m)" for r in present)
      + " | ours / mapper |")
print("|---" * (2 * len(present) + 2) + "|")
ratios, wins = [], 0
for seed in seeds:
    row, centre = [seed], {}
    for r in present:
        cells = table.get((seed, r))
        row += [cells[1], cells[7]] if cells else ["-", "-"]
        try:
            centre[r] = float(cells[7])
        except (TypeError, ValueError):
            pass
    ratio = "-"
    if "mapper" in centre and "parallel" in centre:
        ratios.append(centre["parallel"] / centre["mapper"])
        wins += centre["parallel"] <= centre["mapper"]
        ratio = f"{ratios[-1]:.2f}"
    print("| " + " | ".join(row + [ratio]) + " |")
for r in present:
    values = [float(table[s, r][7]) for s in seeds
              if (s, r) in table and table[s, r][7] not in ("-", "")]
    if values:
        print(f"{r}: centres to the truth mean {statistics.mean(values):.4f} m, "
              f"median {statistics.median(values):.4f} m over {len(values)} seeds")
if ratios:
    print(f"ours / mapper: mean {statistics.mean(ratios):.2f}, median "
          f"{statistics.median(ratios):.2f}; ours the nearer on {wins} of {len(ratios)} seeds")
EOF
