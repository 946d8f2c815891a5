#!/usr/bin/env bash
# COLMAP's mapper on our pairs against mapper on every pair, over several
# generations of one survey plan (issue 13): on one 60-image nadir block
# mapper landed 2.1x farther from the truth on our pairs than on every
# pair, on another 1.06x (docs/benchmarks.md, What COLMAP's mapper makes of
# them), so one generation says little. For each seed: render the survey
# (tools/survey_simulator, GPS noise on the EXIF positions), extract SIFT
# features, match every pair (our matcher, which matches as COLMAP does:
# the truth), run our matcher with its defaults on a copy of the features,
# then stock `colmap mapper` on the exhaustive database and on it cut down
# to our pairs (so the two models differ by the pairs alone), and
# `parallel_mapper` on the same cut database; last, one table of the
# camera centres to the truth (RMS m after a similarity alignment) per
# seed, with the ratios to mapper on every pair, their mean and median.
#
# usage: scripts/study_pair_sets.sh [WORKDIR]
# env:   SEEDS ("7 8 9 10 11 12"), STRIPS (5) STATIONS (12) FEATURES (4000)
#        GPS_NOISE (5) SIMULATOR_ARGS (more survey_simulator options, e.g.
#        "--rig oblique"): the survey; CLUSTER_SIZE (20) OVERLAP (5):
#        parallel_mapper (>= 3 clusters at 60 images); SKIP_PARALLEL (0).
#        Each step's output is kept in WORKDIR/seed_S and not made again by
#        a rerun, so an interrupted study continues where it stopped.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
study=${1:-$(mktemp -d)}
seeds=${SEEDS:-7 8 9 10 11 12}
strips=${STRIPS:-5} stations=${STATIONS:-12} features=${FEATURES:-4000}
ours=${COLMAP_OURS:-$root/build/colmap}
simulator=$root/build/tools/survey_simulator/survey_simulator
metrics="python3 $root/tools/pair_metrics.py"
source "$root/tools/common.sh"
mkdir -p "$study"

# settle DB: out of WAL mode into one file, so that it can be moved or
# copied alone (COLMAP opens it in WAL mode again).
settle() { sqlite3 "$1" 'PRAGMA journal_mode=DELETE;' >/dev/null; }

# map NAME COMMAND_AND_OPTIONS...: a model of $work/NAME.db into
# $work/NAME_model (kept), then "registered rms" in $work/NAME.result.
map() {
  local name=$1 model rms
  shift
  [[ -f $work/$name.result ]] && return
  rm -rf "$work/${name}_model"; mkdir -p "$work/${name}_model"
  timed "$name" "$@" --database_path "$work/$name.db" \
    --image_path "$work/survey/images" --output_path "$work/${name}_model" || true
  model=$(largest_model "$ours" "$work/${name}_model")
  if [[ -z $model ]]; then echo "0 -" >"$work/$name.result"; return; fi
  read -r rms _ <<<"$(center_rms "$ours" "$model" "$work/survey/truth")"
  echo "$("$ours" model_analyzer --path "$model" 2>&1 |
          grep -oP 'Registered images: \K[0-9]+') $rms" >"$work/$name.result"
}

for seed in $seeds; do
  work=$study/seed_$seed
  mkdir -p "$work"
  if [[ ! -f $work/features.db ]]; then
    echo "[study] seed $seed: rendering $strips x $stations stations" >&2
    rm -rf "$work/survey" "$work/features.tmp"*
    # shellcheck disable=SC2086  # the options are words
    render_survey "$ours" "$simulator" "$work" "$work/features.tmp" "$features" \
      --strips "$strips" --stations_per_strip "$stations" --seed "$seed" \
      --gps_noise "${GPS_NOISE:-5}" ${SIMULATOR_ARGS:-}
    mv "$work/features.tmp" "$work/features.db"
  fi
  db=$work/features.db
  if [[ ! -f $work/every.db ]]; then
    echo "[study] seed $seed: every pair" >&2
    n=$(sqlite3 "$db" 'SELECT COUNT(*) FROM images;')
    ours_matcher every_tmp "$db" --VladHnswMatching.selection fixed \
      --VladHnswMatching.fixed_num_neighbors $((n - 1)) --VladHnswMatching.use_priors off \
      --VladHnswMatching.expansion_rounds 0 --VladHnswMatching.pretest_retrieved 0 \
      --VladHnswMatching.topup_min_partners 0
    settle "$work/every_tmp.db"
    mv "$work/every_tmp.db" "$work/every.db"
    mv "$work/every_tmp.pairs" "$work/every.pairs"
  fi
  if [[ ! -f $work/ours.pairs ]]; then
    echo "[study] seed $seed: our matcher (defaults)" >&2
    ours_matcher ours_tmp "$db"
    mv "$work/ours_tmp.pairs" "$work/ours.pairs"
  fi
  if [[ ! -f $work/ours_cut.db ]]; then
    settle "$work/every.db"
    subset_db "$work/every.db" "$work/ours.pairs" "$work/ours_cut.tmp"
    mv "$work/ours_cut.tmp" "$work/ours_cut.db"
  fi
  echo "[study] seed $seed: mapper on every pair and on ours" >&2
  map every "$ours" mapper
  map ours_cut "$ours" mapper
  if [[ ${SKIP_PARALLEL:-0} != 1 ]]; then
    echo "[study] seed $seed: parallel_mapper on ours" >&2
    settle "$work/ours_cut.db"
    [[ -f $work/parallel.db ]] || { cp "$work/ours_cut.db" "$work/parallel.tmp" &&
                                    mv "$work/parallel.tmp" "$work/parallel.db"; }
    map parallel "$ours" parallel_mapper \
      --ParallelMapping.max_cluster_size "${CLUSTER_SIZE:-20}" \
      --ParallelMapping.image_overlap "${OVERLAP:-5}"
  fi
  read -r n p r5 r10 <<<"$($metrics strong "$work/ours.pairs" "$work/every.db" 5 10)"
  echo "$n $p $r5 $r10" >"$work/ours.score"
done

echo
echo "Survey: $strips x $stations stations (${SIMULATOR_ARGS:-nadir}), GPS noise ${GPS_NOISE:-5} m," \
     "$features features; truth: every pair matched; parallel_mapper clusters" \
     "${CLUSTER_SIZE:-20} / ${OVERLAP:-5}"
python3 - "$study" $seeds <<'EOF'
import statistics, sys
study, seeds = sys.argv[1], sys.argv[2:]
def result(seed, name):
    try:
        reg, rms = open(f"{study}/seed_{seed}/{name}.result").read().split()
        return int(reg), (None if rms == "-" else float(rms))
    except OSError:
        return None, None
print("| seed | our pairs / precision / recall@5 / recall@10 | registered (every / ours / parallel) "
      "| mapper, every pair (m) | mapper, our pairs (m) | ratio | parallel_mapper, our pairs (m) | ratio |")
print("|---|---|---|---|---|---|---|---|")
ratios = {"ours_cut": [], "parallel": []}
for seed in seeds:
    score = open(f"{study}/seed_{seed}/ours.score").read().split()
    row = [seed, " / ".join(score)]
    regs, cells = [], []
    every = result(seed, "every")[1]
    for name in ("every", "ours_cut", "parallel"):
        reg, rms = result(seed, name)
        regs.append("-" if reg is None else str(reg))
        if name == "every":
            cells.append("-" if rms is None else f"{rms:.4f}")
            continue
        cells.append("-" if rms is None else f"{rms:.4f}")
        if rms is not None and every:
            ratios[name].append(rms / every)
            cells.append(f"{rms / every:.2f}")
        else:
            cells.append("-")
    print("| " + " | ".join(row + [" / ".join(regs)] + cells) + " |")
for name, label in (("ours_cut", "mapper on our pairs"), ("parallel", "parallel_mapper on our pairs")):
    r = ratios[name]
    if r:
        print(f"{label} / mapper on every pair: mean {statistics.mean(r):.2f}, median "
              f"{statistics.median(r):.2f}, max {max(r):.2f}; <= 1.2 on {sum(x <= 1.2 for x in r)} of {len(r)}")
EOF
