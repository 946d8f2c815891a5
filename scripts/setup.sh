#!/usr/bin/env bash
# Installs everything the project needs from Debian 12 packages, builds
# COLMAP 3.8 (Debian's source package, with patches/) into a cache outside
# the work tree, and builds this project against it into build/.
#
# usage: scripts/setup.sh            (from the repository root)
# env:   COLMAP_EXT_CACHE  cache folder (default /var/cache/colmap_ext)
#        JOBS              parallel build jobs (default: number of cores)
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
cache=${COLMAP_EXT_CACHE:-/var/cache/colmap_ext}
jobs=${JOBS:-$(nproc)}
colmap_version=3.8-1

log() { echo "[setup] $*"; }

install_packages() {
  local pkgs missing=()
  mapfile -t pkgs < <(grep -v '^\s*#' "$root/scripts/deps.txt" | grep -v '^\s*$')
  for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if [[ ${#missing[@]} -eq 0 ]]; then
    log "all Debian packages present"
    return
  fi
  log "installing: ${missing[*]}"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# The cache key: COLMAP version, the configure flags and the patch contents.
colmap_flags=(-DCMAKE_BUILD_TYPE=Release -DGUI_ENABLED=OFF -DOPENGL_ENABLED=OFF
              -DCUDA_ENABLED=OFF -DTESTS_ENABLED=OFF -DCGAL_ENABLED=OFF
              -DIPO_ENABLED=OFF -DCCACHE_ENABLED=OFF)
cache_key() {
  { echo "$colmap_version"; echo "${colmap_flags[*]}"; cat "$root"/patches/*.patch; } \
    | sha256sum | cut -c1-16
}

build_colmap() {
  local key dir
  key=$(cache_key)
  dir="$cache/colmap-$colmap_version-$key"
  if [[ -f "$dir/.complete" ]]; then
    log "COLMAP $colmap_version from cache $dir"
    echo "$dir"
    return
  fi
  log "building COLMAP $colmap_version into $dir (about 20 minutes on 2 cores)" >&2
  mkdir -p "$cache/src"
  "$root/scripts/fetch_colmap_source.sh" "$cache/src" "$colmap_version" >&2
  rm -rf "$dir"
  mkdir -p "$dir"
  cp -a "$cache/src/colmap-${colmap_version%-*}" "$dir/src"
  for p in "$root"/patches/*.patch; do
    log "applying $(basename "$p")" >&2
    patch -d "$dir/src" -p1 --forward --quiet <"$p" >&2
  done
  cmake -S "$dir/src" -B "$dir/build" "${colmap_flags[@]}" \
        -DCMAKE_INSTALL_PREFIX="$dir/install" >"$dir/configure.log" 2>&1 \
    || { cat "$dir/configure.log" >&2; exit 1; }
  make -C "$dir/build" -j"$jobs" >"$dir/build.log" 2>&1 \
    || { tail -50 "$dir/build.log" >&2; exit 1; }
  make -C "$dir/build" install >"$dir/install.log" 2>&1 \
    || { tail -50 "$dir/install.log" >&2; exit 1; }
  touch "$dir/.complete"
  echo "$dir"
}

build_project() {
  local colmap_dir=$1
  cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release \
        -DCOLMAP_DIR="$colmap_dir/install/share/colmap" \
        -DCOLMAP_SOURCE_DIR="$colmap_dir/src"
  cmake --build "$root/build" -j"$jobs"
}

main() {
  install_packages
  mkdir -p "$cache"
  local colmap_dir
  # One build of the cache at a time (a CI run may overlap a session's).
  exec 9>"$cache/.lock"
  flock 9
  colmap_dir=$(build_colmap | tail -1)
  flock -u 9
  build_project "$colmap_dir"
  log "built $root/build/colmap"
}

main "$@"
