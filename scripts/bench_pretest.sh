#!/usr/bin/env bash
# The geometric pretest and the top-up (issue 13), one run: our whole
# matcher on one features-only database with each combination of the two,
# every run's matched pairs scored against exhaustive matching of the same
# features (tools/pair_metrics.py strong: pairs, precision = share that
# verify, strong-partner recall@5 and @10), with the run's time, its
# pretest's share of it and the top-up's weak images and candidates.
#
# usage: scripts/bench_pretest.sh FEATURES_DB EXHAUSTIVE_DB [WORKDIR]
# env: COLMAP_OURS (build/colmap), EXTRA_ARGS (options for every run, e.g.
#      --VladHnswMatching.use_priors off)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
db=${1:?usage: bench_pretest.sh FEATURES_DB EXHAUSTIVE_DB [WORKDIR]}
exhaustive=${2:?usage: bench_pretest.sh FEATURES_DB EXHAUSTIVE_DB [WORKDIR]}
work=${3:-$(mktemp -d)}
ours=${COLMAP_OURS:-$root/build/colmap}
metrics="python3 $root/tools/pair_metrics.py"
source "$root/tools/common.sh"
mkdir -p "$work"
require_features_only
# shellcheck disable=SC2206  # the options are words
extra=(${EXTRA_ARGS:-})

off_pretest=(--VladHnswMatching.pretest_retrieved 0)
off_topup=(--VladHnswMatching.topup_min_partners 0)
run() {  # run NAME OPTIONS...
  echo "[bench] $1: vlad_hnsw_matcher ${*:2} ${extra[*]}" >&2
  ours_matcher "$1" "$db" "${@:2}" "${extra[@]}" --VladHnswMatching.summary_path "$work/$1.json"
}
run defaults
run no_pretest "${off_pretest[@]}"
run no_topup "${off_topup[@]}"
run neither "${off_pretest[@]}" "${off_topup[@]}"

echo
echo "Features: $db ($(sqlite3 "$db" 'SELECT COUNT(*) FROM images;') images); truth: $exhaustive"
printf '| %-40s | %6s | %9s | %8s | %9s | %8s | %11s | %16s |\n' \
  run pairs precision "recall@5" "recall@10" "time (s)" "pretest (s)" "weak / candidates"
printf '|%s|%s|%s|%s|%s|%s|%s|%s|\n' "$(printf -- '-%.0s' {1..42})" \
  -------- ----------- ---------- ----------- ---------- ------------- ------------------
row() {  # row LABEL NAME
  local n p r5 r10 pretest weak
  read -r n p r5 r10 <<<"$($metrics strong "$work/$2.pairs" "$exhaustive" 5 10)"
  pretest=$(python3 -c "import json; d = json.load(open('$work/$2.json')); print(f\"{sum(s['pretest']['seconds'] for s in d['stages'] if 'pretest' in s):.1f}\")")
  weak=$(grep -oP '^Top-up: \K[0-9]+(?= image)' "$work/$2.log" || echo -)
  weak="$weak / $(grep -oP '^Top-up: .*; \K[0-9]+(?= new pairs)' "$work/$2.log" || echo -)"
  printf '| %-40s | %6s | %9s | %8s | %9s | %8s | %11s | %16s |\n' \
    "$1" "$n" "$p" "$r5" "$r10" "$(seconds "$2")" "$pretest" "$weak"
}
row "defaults (pretest, top-up)" defaults
row "top-up only (pretest_retrieved 0)" no_pretest
row "pretest only (topup_min_partners 0)" no_topup
row "neither (the defaults of 2026-12-20)" neither
echo "Times: the whole matcher (retrieval, pretest, matching, expansion, top-up), one run at a time."
