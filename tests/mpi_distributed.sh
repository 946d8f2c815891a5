#!/usr/bin/env bash
# Both commands under mpirun (3 ranks on this machine), against the same
# commands in one process: the same pairs matched, the same verified pairs,
# a database that passes integrity_check, one model with every image, also
# while another program holds the database's lock in bursts; a job killed
# with kill -9 resumes where it stopped; changed inputs are refused.
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# CI runs as root; OpenMPI refuses that unless told (here only, not globally).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# A hung job fails the test instead of running into ctest's timeout.
mpi() { timeout 300 mpirun --oversubscribe -np 3 "$@"; }

MAX_FEATURES=2000 make_survey "$work" 4 10 3
num_images=$(sqlite3 "$work/db.db" "SELECT COUNT(*) FROM images;")
for name in single mpi killed; do cp "$work/db.db" "$work/$name.db"; done
# Pretesting 1,000 of the (at most) 2,000 features: the retrieved pairs are
# pretested, not passed whole, so the ranks pretest their blocks.
match_args=(--VladHnswMatching.block_size 20 --VladHnswMatching.pretest_num_features 1000)

# --- The matcher ---------------------------------------------------------
logged "$work/single.log" "$COLMAP" vlad_hnsw_matcher --database_path "$work/single.db" "${match_args[@]}" \
  --VladHnswMatching.summary_path "$work/single.json"
logged "$work/mpi.log" mpi "$COLMAP" vlad_hnsw_matcher --database_path "$work/mpi.db" "${match_args[@]}" \
  --VladHnswMatching.summary_path "$work/mpi.json"
grep -E '^(MPI|Matching):' "$work/mpi.log" || true
check "the MPI matcher says it runs on 3 ranks" test "$(json_value "$work/mpi.json" 'd["ranks"]')" -eq 3
blocks=$(stage_value "$work/mpi.json" matching blocks_per_rank)
check "blocks were matched on all 3 ranks ($blocks)" \
  test "$(python3 -c "print(len([n for n in $blocks if n > 0]))" 2>/dev/null)" = 3
check "the same pairs are matched as in one process" \
  test "$(matched_pairs "$work/single.db" | sha256sum)" = "$(matched_pairs "$work/mpi.db" | sha256sum)"
verified_pairs "$work/single.db" >"$work/single.pairs"
verified_pairs "$work/mpi.db" >"$work/mpi.pairs"
n_single=$(wc -l <"$work/single.pairs")
n_mpi=$(wc -l <"$work/mpi.pairs")
n_common=$(LC_ALL=C comm -12 "$work/single.pairs" "$work/mpi.pairs" | wc -l)
n_max=$(( n_single > n_mpi ? n_single : n_mpi ))
echo "verified pairs: one process $n_single, MPI $n_mpi, common $n_common"
check ">= 98 % of the verified pairs agree ($n_common of $n_max)" \
  test $((100 * n_common)) -ge $((98 * n_max))
check "the MPI database is consistent" db_consistent "$work/mpi.db"
# The pretest of the retrieved pairs ran block by block on the ranks and
# decided as in one process.
pretest_of() { json_value "$1" '[(s["pretest"]["candidates"], s["pretest"]["tested"], s["pretest"]["passed"]) for s in d["stages"] if "pretest" in s]'; }
check "the ranks pretested the retrieved pairs ($(pretest_of "$work/mpi.json"))" \
  test "$(json_value "$work/mpi.json" 'd["stages"][0]["pretest"]["tested"] > 0')" = true
check "... with the one process's figures ($(pretest_of "$work/single.json"))" \
  test "$(pretest_of "$work/mpi.json")" = "$(pretest_of "$work/single.json")"

# The expansion rounds (two by default, then follow-ups while images still
# find strong partners) go to the ranks too, as many as in one process.
stage_names() { json_value "$1" '[x["name"] for x in d["stages"]]'; }
check "under MPI the expansion rounds and the top-up follow the matching ($(stage_names "$work/mpi.json"))" \
  test "$(json_value "$work/mpi.json" '(lambda n: len(n) >= 4 and n == ["matching"] + ["expansion %d" % (i + 1) for i in range(len(n) - 2)] + ["top-up"])([x["name"] for x in d["stages"]])')" = true
check "... the same stages as in one process" \
  test "$(stage_names "$work/mpi.json")" = "$(stage_names "$work/single.json")"
check "... and the first is matched on the ranks" \
  test "$(json_value "$work/mpi.json" 'd["stages"][1]["already_matched"] == 0 and d["stages"][1]["matched_now"] > 0 and len([n for n in d["stages"][1]["blocks_per_rank"] if n > 0]) > 1')" = true

# Killed (mpirun and its ranks, kill -9) after its second block: a rerun
# under MPI matches only the rest.
setsid mpirun --oversubscribe -np 3 "$COLMAP" vlad_hnsw_matcher \
  --database_path "$work/killed.db" "${match_args[@]}" >"$work/killed.log" 2>&1 &
job=$!
check "the killed matcher committed two blocks" wait_for_line "^Matching block \[2/" "$work/killed.log"
kill -9 -- "-$job"
wait "$job" 2>/dev/null || true
# no_process PATTERN: no process whose command line holds PATTERN, within
# 10 s (the ranks die with mpirun, PR_SET_PDEATHSIG; a loaded machine may
# take a moment to reap them).
process_gone() { ! pgrep -f "$1" >/dev/null; }
no_process() { wait_until 100 process_gone "$1"; }
check "no rank outlives a killed mpirun" no_process "database_path $work/killed.db"
committed=$(sqlite3 "$work/killed.db" "SELECT COUNT(*) FROM matches;")
check "the killed run's database is consistent ($committed pairs committed)" \
  db_consistent "$work/killed.db"
logged "$work/resumed.log" mpi "$COLMAP" vlad_hnsw_matcher --database_path "$work/killed.db" "${match_args[@]}" \
  --VladHnswMatching.summary_path "$work/resumed.json"
grep -E '^(Matching|Expansion [0-9]):' "$work/resumed.log" || true
check "the rerun skips the $committed committed pairs" \
  test "$(json_value "$work/resumed.json" 'sum(x["already_matched"] for x in d["stages"])')" -eq "$committed"
check "... and then holds the same pairs as one process" \
  test "$(matched_pairs "$work/single.db" | sha256sum)" = "$(matched_pairs "$work/killed.db" | sha256sum)"

# --- parallel_mapper -----------------------------------------------------
# Held to the one-process run's tolerances (tests/e2e_parallel_mapper.sh).
before=$(sha "$work/mpi.db")
pm_args=(--database_path "$work/mpi.db" --image_path "$work/survey/images"
         --ParallelMapping.max_cluster_size 12 --ParallelMapping.image_overlap 6)
logged "$work/pm.log" mpi "$COLMAP" parallel_mapper "${pm_args[@]}" --output_path "$work/sparse"
grep -E '^(MPI|Cluster [0-9]+ on rank)|^  Model' "$work/pm.log" || true
ranks=$(json_value "$work/sparse/summary.json" 'len(set(c["rank"] for c in d["clusters"]))')
check "clusters were mapped on all 3 ranks ($ranks)" test "$ranks" -eq 3
check "... each cluster's line saying the time elapsed and left" \
  progress_lines "$work/pm.log" "^Cluster [0-9]+ on rank [0-9]+: .*; \[([0-9]+)/([0-9]+)\] "
model_checks() {  # model_checks LABEL MODEL
  local stats registered error
  stats=$("$COLMAP" model_analyzer --path "$2" 2>&1)
  registered=$(grep -oP 'Registered images: \K[0-9]+' <<<"$stats" || echo 0)
  error=$(grep -oP 'Mean reprojection error: \K[0-9.]+' <<<"$stats" || echo 99)
  check "$1: one model" test ! -d "$(dirname "$2")/1"
  check "$1: every image registered ($registered of $num_images)" test "$registered" -eq "$num_images"
  check "$1: mean reprojection error < 1 px ($error)" python3 -c "import sys; sys.exit(0 if $error < 1 else 1)"
  check_centres "$2" "$work/survey/truth" "$num_images" 0.3
}
model_checks "MPI" "$work/sparse/0"
check "parallel_mapper under MPI left the database byte-identical" test "$before" = "$(sha "$work/mpi.db")"

# Another program (a COLMAP GUI, an sqlite3 shell) holding the database's
# lock in bursts while the ranks read it: stock COLMAP's connections do not
# wait, and its SQLITE3_CALL exits the process, so every rank, not only
# rank 0, must wait as --ParallelMapping.lock_timeout says. Held 0.5 s, free
# 0.03 s; rolled back, so the database stays as it was.
python3 -c 'import sqlite3, time
while True:
    c = sqlite3.connect("'"$work/mpi.db"'", timeout=60, isolation_level=None)
    c.execute("PRAGMA locking_mode=EXCLUSIVE")
    c.execute("BEGIN EXCLUSIVE")
    time.sleep(0.5)
    c.execute("ROLLBACK")
    c.close()
    time.sleep(0.03)' &
holder=$!
status=0
logged "$work/pm_locked.log" mpi "$COLMAP" parallel_mapper "${pm_args[@]}" \
  --output_path "$work/locked" || status=$?
kill "$holder"; wait "$holder" 2>/dev/null || true
check "under MPI every rank waits for a lock held in bursts (exit $status)" test "$status" -eq 0
check "... no SQLite error on any rank" bash -c "! grep -q 'SQLite error' '$work/pm_locked.log'"
check "... and the model is the unlocked run's, byte for byte" same_model "$work/locked/0" "$work/sparse/0"
check "... and the database is as it was" test "$before" = "$(sha "$work/mpi.db")"

# Killed right after the first cluster model appears in the workspace.
setsid mpirun --oversubscribe -np 3 "$COLMAP" parallel_mapper "${pm_args[@]}" \
  --output_path "$work/resumed" >"$work/pm_killed.log" 2>&1 &
job=$!
# Finished clusters only (a cluster is written under a temporary name first).
finished_clusters() {
  find "$work/resumed/workspace" -maxdepth 1 -regextype posix-extended \
    -regex '.*/cluster_[0-9]+' 2>/dev/null | wc -l
}
for _ in $(seq 900); do
  [[ $(finished_clusters) -ge 1 ]] && break
  sleep 0.1
done
kill -9 -- "-$job"
wait "$job" 2>/dev/null || true
check "no rank outlives the killed parallel_mapper" no_process "output_path $work/resumed"
finished=$(finished_clusters)
check "the killed job left finished clusters ($finished) and no model" \
  bash -c "test $finished -ge 1 && ! test -d '$work/resumed/0'"
logged "$work/pm_resumed.log" mpi "$COLMAP" parallel_mapper "${pm_args[@]}" --output_path "$work/resumed"
grep -E '^Cluster [0-9]+ on rank' "$work/pm_resumed.log" || true
reused=$(json_value "$work/resumed/summary.json" 'len([c for c in d["clusters"] if c["reused"]])')
mapped=$(json_value "$work/resumed/summary.json" 'len([c for c in d["clusters"] if not c["reused"]])')
check "the rerun reused the $finished finished cluster(s) ($reused)" test "$reused" -eq "$finished"
check "... and mapped only the others ($mapped)" test "$mapped" -ge 1
model_checks "MPI, resumed" "$work/resumed/0"
check "... the uninterrupted MPI run's model, byte for byte" same_model "$work/resumed/0" "$work/sparse/0"

# Changed inputs under the workspace: refused; --overwrite 1 recomputes.
status=0
mpi "$COLMAP" parallel_mapper "${pm_args[@]}" --output_path "$work/resumed" \
  --ParallelMapping.init_num_trials 3 >"$work/pm_changed.log" 2>&1 || status=$?
check "changed options under the workspace are refused under MPI" \
  bash -c "test $status -ne 0 && grep -q 'holds a run of other inputs' '$work/pm_changed.log'"
logged "$work/pm_overwrite.log" mpi "$COLMAP" parallel_mapper "${pm_args[@]}" --output_path "$work/resumed" \
  --ParallelMapping.init_num_trials 3 --overwrite 1
check "--overwrite 1 maps every cluster afresh under MPI" \
  test "$(json_value "$work/resumed/summary.json" 'len(d["clusters"]) > 0 and not any(c["reused"] for c in d["clusters"])')" = true
status=0
mpi "$COLMAP" parallel_mapper "${pm_args[@]}" --output_path "$work/staged" \
  --ParallelMapping.stage partition >"$work/pm_stage.log" 2>&1 || status=$?
check "a batch stage under mpirun is refused with a message" \
  bash -c "test $status -ne 0 && grep -q 'under mpirun' '$work/pm_stage.log'"
finish
