#!/usr/bin/env python3
"""Where a mapping run's CPU time goes, by stage, from a perf profile.

Reads the text of `perf script` (samples with call stacks: `perf record
--call-graph dwarf`) of a `colmap mapper` or `colmap parallel_mapper` run
and prints one table: for each stage (where in the pipeline: a cluster's
incremental mapping, the merge, the final refinement) and step (what COLMAP
or our code was doing: registration, triangulation, local or global BA, ...)
the samples, their share and the CPU seconds they stand for.

A sample's stage is the outermost stage function on its stack and its step
the innermost step function (so the track completion inside a local BA is
counted as tracks, not as BA). The names are COLMAP 3.8's and ours; a
sample with none of them is "other".

usage: perf script -i perf.data | tools/perf_phases.py --frequency 49
"""
import argparse
import collections
import re
import sys

# (stage, pattern): the outermost match on a stack names its stage.
STAGES = [
    ("refinement", r"parallel_sfm::RefineGlobally\b|ParallelMapper::RefineModels"),
    ("merge", r"ParallelMapper::MergeModels|ModelMerger::Merge"),
    ("partition", r"ParallelMapper::PartitionScene|ScenePartitioner::"),
    ("view graph", r"ViewGraph::|ReadViewGraph|ReadVerifiedPairs"),
    ("incremental mapping", r"IncrementalMapperController::Run\b"),
]

# (step, pattern): the innermost match on a stack names its step.
STEPS = [
    ("database load", r"DatabaseCache::Load|colmap::Database::"),
    ("initial pair", r"IncrementalMapper::(FindInitialImagePair|RegisterInitialImagePair|"
                     r"EstimateInitialTwoViewGeometry|FindFirstInitialImage|"
                     r"FindSecondInitialImage)"),
    ("next-image choice", r"IncrementalMapper::FindNextImages"),
    ("registration (PnP)", r"IncrementalMapper::RegisterNextImage"),
    ("triangulation", r"IncrementalMapper::TriangulateImage|"
                      r"IncrementalTriangulator::TriangulateImage|"
                      r"parallel_sfm::TriangulateAcrossBorders"),
    ("retriangulation", r"IncrementalMapper::Retriangulate|IncrementalTriangulator::Retriangulate"),
    ("track completion / merging", r"IncrementalMapper::(CompleteTracks|MergeTracks)|"
                                   r"IncrementalTriangulator::(CompleteTracks|MergeTracks|"
                                   r"CompleteAllTracks|MergeAllTracks|CompleteImage)|"
                                   r"parallel_sfm::CompleteTracks"),
    ("local BA", r"IncrementalMapper::AdjustLocalBundle"),
    ("global BA", r"IncrementalMapper::AdjustGlobalBundle|"
                  r"IncrementalMapper::AdjustParallelGlobalBundle"),
    ("tie-point BA", r"parallel_sfm::AdjustOnTiePoints"),
    ("all-points BA", r"parallel_sfm::(\(anonymous namespace\)::)?RefineAllPoints"),
    ("tie-point choice", r"parallel_sfm::SelectTiePoints"),
    ("point re-estimation", r"parallel_sfm::(\(anonymous namespace\)::)?ReestimatePoints|"
                            r"parallel_sfm::UpdatePointErrors"),
    ("filters", r"IncrementalMapper::(FilterPoints|FilterImages)|parallel_sfm::FilterPoints"),
    ("colours", r"ExtractColorsForImage"),
    ("model writing", r"Reconstruction::Write|WriteModel|WriteSnapshot"),
]

STAGE_RES = [(name, re.compile(pattern)) for name, pattern in STAGES]
STEP_RES = [(name, re.compile(pattern)) for name, pattern in STEPS]


def read_samples(lines):
    """Yields each sample's frame symbols, leaf first."""
    frames = []
    in_sample = False
    for line in lines:
        if not line.strip():
            if in_sample:
                yield frames
            frames, in_sample = [], False
        elif line[0] in " \t":
            parts = line.strip().split(None, 1)
            frames.append(parts[1] if len(parts) > 1 else "")
        else:
            frames, in_sample = [], True
    if in_sample:
        yield frames


def classify(frames):
    """(stage, step) of one sample's stack, leaf first."""
    stage = "other"
    for symbol in reversed(frames):
        hit = next((name for name, rx in STAGE_RES if rx.search(symbol)), None)
        if hit:
            stage = hit
            break
    step = "other"
    for symbol in frames:
        hit = next((name for name, rx in STEP_RES if rx.search(symbol)), None)
        if hit:
            step = hit
            break
    return stage, step


def tabulate(samples, frequency):
    counts = collections.Counter(classify(frames) for frames in samples)
    total = sum(counts.values())
    rows = []
    for (stage, step), n in sorted(counts.items(), key=lambda kv: -kv[1]):
        rows.append((stage, step, n, n / total if total else 0, n / frequency))
    return total, rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frequency", type=float, required=True,
                        help="perf record's -F (samples per second per thread)")
    parser.add_argument("--min_share", type=float, default=0.002,
                        help="rows below this share are summed into 'the rest'")
    args = parser.parse_args()
    total, rows = tabulate(read_samples(sys.stdin), args.frequency)
    print(f"{total} samples, {total / args.frequency:.1f} CPU s")
    print("| stage | step | samples | share | CPU s |")
    print("|---|---|---|---|---|")
    rest = [0, 0.0, 0.0]
    for stage, step, n, share, seconds in rows:
        if share < args.min_share:
            rest = [rest[0] + n, rest[1] + share, rest[2] + seconds]
            continue
        print(f"| {stage} | {step} | {n} | {share:.3f} | {seconds:.1f} |")
    if rest[0]:
        print(f"| the rest | | {rest[0]} | {rest[1]:.3f} | {rest[2]:.1f} |")
    stage_totals = collections.defaultdict(float)
    for stage, _, _, share, _ in rows:
        stage_totals[stage] += share
    print("stages: " + ", ".join(f"{s} {v:.3f}" for s, v in
                                 sorted(stage_totals.items(), key=lambda kv: -kv[1])))


if __name__ == "__main__":
    main()
