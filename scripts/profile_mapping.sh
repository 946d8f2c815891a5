#!/usr/bin/env bash
# Where a mapping run's time goes (issue 42): runs one `colmap mapper` or
# `colmap parallel_mapper` command under `perf record` (call stacks by DWARF
# unwinding, FREQUENCY samples per second and thread) and prints the CPU
# time by stage and step (tools/perf_phases.py), with the run's wall time.
# Bundle adjustments run on the mapping thread only with
# --Mapper.num_threads 1 (Ceres' own worker threads carry no stage on their
# stacks): pass it to see the BAs by stage.
#
# usage: scripts/profile_mapping.sh WORKDIR COLMAP SUBCOMMAND OPTIONS...
#   e.g. scripts/profile_mapping.sh /tmp/prof build/colmap parallel_mapper \
#          --database_path db.db --image_path images --output_path /tmp/prof/out \
#          --Mapper.num_threads 1
# env: FREQUENCY (49)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:?usage: profile_mapping.sh WORKDIR COLMAP SUBCOMMAND OPTIONS...}
shift
frequency=${FREQUENCY:-49}
command -v perf >/dev/null || { echo "error: perf is missing (apt-get install linux-perf)" >&2; exit 1; }
mkdir -p "$work"
/usr/bin/time -f "%e %M" -o "$work/run.time" \
  perf record -q -F "$frequency" --call-graph dwarf,16384 -o "$work/perf.data" "$@" \
  >"$work/run.log" 2>&1
echo "Wall time: $(cut -d' ' -f1 "$work/run.time") s, peak $(( $(cut -d' ' -f2 "$work/run.time") / 1024 )) MiB (under perf)"
grep -o "Elapsed: partition.*" "$work/run.log" || true
perf script -i "$work/perf.data" 2>/dev/null | python3 "$root/tools/perf_phases.py" --frequency "$frequency"
