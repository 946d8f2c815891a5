#!/usr/bin/env bash
# docs/options.md lists every option of both commands as the binary has it:
# its generated tables, made again from `colmap ... -h`, are what the page
# holds (tools/options_doc.py), and vlad_hnsw_matcher has at most 28
# options of its own (issue 40).
source "$(dirname "$0")/lib.sh"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
doc=$(dirname "$0")/../docs/options.md
python3 "$(dirname "$0")/../tools/options_doc.py" "$COLMAP" "$doc" >"$work/options.md"
check "docs/options.md's tables are the binary's options (else: python3 tools/options_doc.py build/colmap docs/options.md)" \
  cmp -s "$doc" "$work/options.md"
diff "$doc" "$work/options.md" | head -20 || true
num_matcher=$("$COLMAP" vlad_hnsw_matcher -h 2>&1 | grep -c '^  --VladHnswMatching\.')
check "vlad_hnsw_matcher has at most 28 options of its own ($num_matcher)" test "$num_matcher" -le 28
num_mapper=$("$COLMAP" parallel_mapper -h 2>&1 | grep -c '^  --ParallelMapping\.')
check "the page names all $((num_matcher + num_mapper)) of both commands" \
  test "$(grep -c '^| `\(VladHnswMatching\|ParallelMapping\)\.' "$doc")" -eq $((num_matcher + num_mapper))
# A stale page fails: one option's default changed in a copy.
sed 's/| `VladHnswMatching.num_words` | `256` |/| `VladHnswMatching.num_words` | `64` |/' "$doc" >"$work/stale.md"
python3 "$(dirname "$0")/../tools/options_doc.py" "$COLMAP" "$work/stale.md" >"$work/fixed.md"
check "... and a stale copy is told apart" bash -c "! cmp -s '$work/stale.md' '$work/fixed.md'"
finish
