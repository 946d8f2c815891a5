#!/usr/bin/env bash
# Downloads and unpacks Debian's source package of COLMAP into DEST without
# touching the system's apt configuration: a deb-src entry is derived at run
# time from the machine's own binary entries and used through a private apt
# configuration (own source list, own package lists, own cache).
#
# usage: scripts/fetch_colmap_source.sh DEST [VERSION]
set -euo pipefail

dest=${1:?usage: fetch_colmap_source.sh DEST [VERSION]}
version=${2:-3.8-1}
upstream=${version%-*}

if [[ -f "$dest/colmap-$upstream/CMakeLists.txt" ]]; then
  echo "COLMAP $version sources already in $dest/colmap-$upstream"
  exit 0
fi

apt_dir=$(mktemp -d)
trap 'rm -rf "$apt_dir"' EXIT
mkdir -p "$apt_dir/sources.list.d" "$apt_dir/lists/partial" "$apt_dir/cache/archives/partial"

# Every binary source entry of the machine becomes a source-package entry.
found=0
for f in /etc/apt/sources.list.d/*.sources; do
  [[ -f "$f" ]] || continue
  sed -e 's/^Types:.*deb\b.*/Types: deb-src/' "$f" >"$apt_dir/sources.list.d/$(basename "$f")"
  found=1
done
for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
  [[ -f "$f" ]] || continue
  grep -E '^deb ' "$f" | sed -e 's/^deb /deb-src /' >>"$apt_dir/sources.list.d/derived.list" || true
  found=1
done
if [[ $found -eq 0 ]]; then
  echo "error: no apt source entries under /etc/apt to derive a deb-src entry from" >&2
  exit 1
fi

apt_opts=(-o "Dir::Etc::SourceParts=$apt_dir/sources.list.d"
          -o "Dir::Etc::SourceList=/dev/null"
          -o "Dir::State::Lists=$apt_dir/lists"
          -o "Dir::Cache=$apt_dir/cache"
          -o "Debug::NoLocking=1")

apt-get "${apt_opts[@]}" update -qq
mkdir -p "$dest"
(cd "$dest" && apt-get "${apt_opts[@]}" source --download-only "colmap=$version")
dsc=$(ls "$dest"/colmap_"$version".dsc)
(cd "$dest" && dpkg-source --no-check -x "$(basename "$dsc")" "colmap-$upstream")
echo "COLMAP $version sources unpacked in $dest/colmap-$upstream"
