#!/usr/bin/env python3
"""Seeded fuzzing of COLMAP databases: writes corrupted variants of a small
valid database (one fault each, at a random image or pair) and runs
vlad_hnsw_matcher and parallel_mapper on every variant. None may crash or
hang: each must exit 1 with an "ERROR:" line, or 0 where the fault is one the
command does not read (IGNORED_BY) or ignores with a WARNING (WARNED). Prints a tally per fault kind and exits non-zero on any failure.

usage: fuzz_database.py COLMAP VALID_DB IMAGE_DIR WORK_DIR [--variants N]
                        [--seed S] [--jobs J]
"""
import argparse
import collections
import concurrent.futures
import math
import os
import random
import shutil
import sqlite3
import struct
import subprocess
import sys

TIMEOUT_S = 120


def pick(con, rng, table, key):
    rows = [r[0] for r in con.execute(f"SELECT {key} FROM {table}")]
    return rng.choice(rows) if rows else None


def change_int(column, table, key):
    def fault(con, rng):
        k = pick(con, rng, table, key)
        delta = rng.choice([-7, -3, -1, 1, 2, 5, 1000, -(1 << 20)])
        con.execute(f"UPDATE {table} SET {column} = {column} + ? WHERE {key} = ?", (delta, k))
    return fault


def set_value(column, table, key, values):
    def fault(con, rng):
        k = pick(con, rng, table, key)
        con.execute(f"UPDATE {table} SET {column} = ? WHERE {key} = ?", (rng.choice(values), k))
    return fault


def truncate_blob(column, table, key):
    def fault(con, rng):
        k = pick(con, rng, table, key)
        (blob,) = con.execute(f"SELECT {column} FROM {table} WHERE {key} = ?", (k,)).fetchone()
        blob = blob or b""
        cut = rng.randrange(0, max(1, len(blob)))
        con.execute(f"UPDATE {table} SET {column} = ? WHERE {key} = ?", (blob[:cut], k))
    return fault


def null_blob(column, table, key):
    def fault(con, rng):
        k = pick(con, rng, table, key)
        con.execute(f"UPDATE {table} SET {column} = NULL WHERE {key} = ?", (k,))
    return fault


def nonfinite_keypoint(con, rng):
    k = pick(con, rng, "keypoints", "image_id")
    (blob,) = con.execute("SELECT data FROM keypoints WHERE image_id = ?", (k,)).fetchone()
    values = list(struct.unpack(f"<{len(blob) // 4}f", blob))
    values[rng.randrange(len(values))] = rng.choice([math.nan, math.inf, -math.inf])
    con.execute("UPDATE keypoints SET data = ? WHERE image_id = ?",
                (struct.pack(f"<{len(values)}f", *values), k))


def fewer_descriptors(con, rng):
    """Blob and rows agree, but there are fewer descriptors than keypoints."""
    k = pick(con, rng, "descriptors", "image_id")
    rows, blob = con.execute("SELECT rows, data FROM descriptors WHERE image_id = ?", (k,)).fetchone()
    drop = rng.randrange(1, max(2, rows))
    con.execute("UPDATE descriptors SET rows = ?, data = ? WHERE image_id = ?",
                (rows - drop, blob[: (rows - drop) * 128], k))


def inlier_index_out_of_range(con, rng):
    k = pick(con, rng, "two_view_geometries WHERE rows > 0", "pair_id")
    rows, blob = con.execute("SELECT rows, data FROM two_view_geometries WHERE pair_id = ?", (k,)).fetchone()
    idx = list(struct.unpack(f"<{2 * rows}I", blob))
    idx[rng.randrange(len(idx))] = rng.choice([100000, 2**31, 2**32 - 1])
    con.execute("UPDATE two_view_geometries SET data = ? WHERE pair_id = ?",
                (struct.pack(f"<{len(idx)}I", *idx), k))


def schema_without_priors(con, rng):
    """The images table of COLMAP 3.9+, whose priors moved to pose_priors."""
    con.executescript(
        "CREATE TABLE images_new (image_id INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL,"
        " name TEXT NOT NULL UNIQUE, camera_id INTEGER NOT NULL);"
        "INSERT INTO images_new SELECT image_id, name, camera_id FROM images;"
        "DROP TABLE images; ALTER TABLE images_new RENAME TO images;")


def drop_table(con, rng):
    table = rng.choice(["cameras", "images", "keypoints", "descriptors", "matches",
                        "two_view_geometries"])
    con.execute(f"DROP TABLE {table}")


def newer_user_version(con, rng):
    con.execute(f"PRAGMA user_version = {rng.choice([3900, 4000, 40000])}")


def orphan_rows(con, rng):
    """Rows of an image that is not in the database: COLMAP ignores them."""
    k = pick(con, rng, "keypoints", "image_id")
    con.execute("INSERT INTO keypoints SELECT 9999, rows, cols, data FROM keypoints WHERE image_id = ?", (k,))


def orphan_pair(con, rng):
    pair_id = 2147483647 * 1 + 9999
    con.execute("INSERT INTO two_view_geometries SELECT ?, rows, cols, data, config, F, E, H, qvec, tvec"
                " FROM two_view_geometries LIMIT 1", (pair_id,))
    con.execute("INSERT INTO matches SELECT ?, rows, cols, data FROM matches LIMIT 1", (pair_id,))


FAULTS = {
    "keypoints truncated": truncate_blob("data", "keypoints", "image_id"),
    "keypoints NULL": null_blob("data", "keypoints", "image_id"),
    "keypoint rows != blob": change_int("rows", "keypoints", "image_id"),
    "keypoint cols wrong": set_value("cols", "keypoints", "image_id", [0, 1, 3, 5, 7, 128, -2]),
    "keypoint NaN/inf": nonfinite_keypoint,
    "descriptors truncated": truncate_blob("data", "descriptors", "image_id"),
    "descriptor rows != blob": change_int("rows", "descriptors", "image_id"),
    "descriptor cols wrong": set_value("cols", "descriptors", "image_id", [0, 64, 127, 129, -128]),
    "fewer descriptors than keypoints": fewer_descriptors,
    "image's camera missing": set_value("camera_id", "images", "image_id", [999, -1, 0]),
    "camera model unknown": set_value("model", "cameras", "camera_id", [-1, 11, 99]),
    "camera params truncated": truncate_blob("params", "cameras", "camera_id"),
    "camera size invalid": set_value("width", "cameras", "camera_id", [0, -640]),
    "matches truncated": truncate_blob("data", "matches", "pair_id"),
    "match rows != blob": change_int("rows", "matches", "pair_id"),
    "two-view rows != blob": change_int("rows", "two_view_geometries", "pair_id"),
    "two-view cols wrong": set_value("cols", "two_view_geometries", "pair_id", [1, 3, 4]),
    "two-view data truncated": truncate_blob("data", "two_view_geometries", "pair_id"),
    "two-view F/E/H wrong size": truncate_blob("F", "two_view_geometries", "pair_id"),
    "two-view qvec wrong size": set_value("qvec", "two_view_geometries", "pair_id", [b"\0" * 8, b"\1" * 40]),
    "inlier index out of range": inlier_index_out_of_range,
    "schema of COLMAP 3.9+": schema_without_priors,
    "a table missing": drop_table,
    "newer user_version": newer_user_version,
    "orphan keypoint rows": orphan_rows,
    "orphan pair rows": orphan_pair,
}


# Faults a command may pass over with exit 0, because it never reads that
# data (the matcher reads only the inlier counts of two-view geometries), or
# because COLMAP ignores it too (then a WARNING must say so).
IGNORED_BY = {"inlier index out of range": {"vlad_hnsw_matcher"}}
WARNED = {"orphan keypoint rows": "not in its images table",
          "orphan pair rows": "not in its images table"}


def make_variant(valid_db, path, kind, seed):
    shutil.copyfile(valid_db, path)
    con = sqlite3.connect(path)
    FAULTS[kind](con, random.Random(seed))
    con.commit()
    con.close()


def run(cmd):
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           timeout=TIMEOUT_S, text=True, errors="replace")
        return p.returncode, p.stdout
    except subprocess.TimeoutExpired as e:
        return "timeout", (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")


def judge(kind, command, status, out):
    lines = out.splitlines()
    if status == 1 and "ERROR:" in out:
        return True, next(l for l in lines if "ERROR:" in l)
    if status == 0 and kind in WARNED and WARNED[kind] in out:
        return True, next(l for l in lines if WARNED[kind] in l)
    if status == 0 and command in IGNORED_BY.get(kind, ()):
        return True, "(exit 0: this command does not read that data)"
    return False, f"exit {status}: " + " | ".join(out.strip().splitlines()[-3:])


def trial(args, i, kind):
    db = os.path.join(args.work, f"v{i}.db")
    make_variant(args.valid_db, db, kind, args.seed * 100003 + i)
    out_dir = os.path.join(args.work, f"sparse{i}")
    commands = {
        "vlad_hnsw_matcher": [args.colmap, "vlad_hnsw_matcher", "--database_path", db,
                              "--SiftMatching.num_threads", "1",
                              "--VladHnswMatching.num_neighbors", "5",
                              "--VladHnswMatching.fixed_num_neighbors", "5"],
        "parallel_mapper": [args.colmap, "parallel_mapper", "--database_path", db,
                            "--image_path", args.image_dir, "--output_path", out_dir,
                            "--Mapper.num_threads", "1"],
    }
    results = []
    for name, cmd in commands.items():
        ok, message = judge(kind, name, *run(cmd))
        results.append((kind, name, ok, message))
    for f in os.listdir(args.work):
        if f.startswith(f"v{i}.db"):
            os.remove(os.path.join(args.work, f))
    shutil.rmtree(out_dir, ignore_errors=True)
    return results


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("colmap")
    parser.add_argument("valid_db")
    parser.add_argument("image_dir")
    parser.add_argument("work")
    parser.add_argument("--variants", type=int, default=520)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    os.makedirs(args.work, exist_ok=True)
    rng = random.Random(args.seed)
    kinds = sorted(FAULTS)
    plan = [kinds[i % len(kinds)] if i < len(kinds) else rng.choice(kinds)
            for i in range(args.variants)]
    tally = collections.defaultdict(lambda: [0, 0])
    examples = {}
    failures = []
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        for results in pool.map(lambda ik: trial(args, *ik), enumerate(plan)):
            for kind, name, ok, message in results:
                tally[kind][0 if ok else 1] += 1
                examples.setdefault((kind, name), message)
                if not ok:
                    failures.append(f"{kind} / {name}: {message}")
    print(f"{'fault':36s} runs  failed  example message (vlad_hnsw_matcher)")
    for kind in kinds:
        good, bad = tally[kind]
        print(f"{kind:36s} {good + bad:4d}  {bad:6d}  {examples.get((kind, 'vlad_hnsw_matcher'), '')[:150]}")
    for f in failures[:20]:
        print("FAILED:", f)
    runs = sum(g + b for g, b in tally.values())
    print(f"fuzz: {len(plan)} variants, {runs} runs, {len(failures)} crashed, hung or unclear")
    print(f"{runs - len(failures)} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
