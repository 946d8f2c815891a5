#!/usr/bin/env bash
# The survey matrix's smallest rows (scripts/bench_pair_matrix.sh, ROWSET
# small): a nadir grid, the same without GPS, two flights at different
# heights and an orbit around a point (whose strong partners lie across the
# circle, beyond the two expansion rounds every image takes), each with every
# pair matched for the truth. On every row our
# defaults must reach issue 40's targets: matched precision >= 0.95 and
# strong-10 recall >= 0.99 with GPS (0.90 / 0.98 without), never below
# use_priors off's strong-10 and with no more matched pairs than it, and
# stock mapper registering on their pairs every image it registers on every
# pair. The full matrix is the benchmark.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

status=0
ROWSET=small METHODS="defaults priors_off" CHECK_TARGETS=1 CACHE="$work/cache" \
  COLMAP_OURS="$COLMAP" COLMAP_STOCK="$COLMAP" MAX_FEATURES=1500 \
  logged "$work/matrix.log" bash "$(dirname "$0")/../scripts/bench_pair_matrix.sh" "$work/run" || status=$?
grep -E '^\| small_|targets' "$work/matrix.log" || true
check "the matrix's small rows ran (4 rows of our defaults)" \
  test "$(grep -c '^| small_[a-z_]* | [0-9]* | ours, defaults |' "$work/run/matrix.md")" -eq 4
check "on every small row the defaults reach the targets" test "$status" -eq 0 -a \
  "$(grep -c 'targets met' "$work/matrix.log")" -eq 4
finish
