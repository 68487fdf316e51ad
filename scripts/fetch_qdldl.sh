#!/usr/bin/env bash
# Fetches the QDLDL C sources that the `osqp` feature's C build (osqp-sys 1.0) needs.
#
# osqp-sys's CMake build clones QDLDL from a git host at build time, which fails on machines
# that reach only package registries. This script takes the same sources from the `qdldl`
# source distribution on PyPI (via pip) and unpacks them to target/qdldl-src; the CMake hook
# scripts/osqp_offline.cmake (wired through .cargo/config.toml) points OSQP's FetchContent at
# them. Run it once before `cargo build --features osqp`. Needs python3 (venv + pip) and cmake.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dest="$root/target/qdldl-src"
version="0.1.9.post1"
if [ -f "$dest/c/qdldl/CMakeLists.txt" ]; then
    echo "qdldl sources already in $dest"
    exit 0
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
python3 -m venv "$tmp/venv"
"$tmp/venv/bin/pip" install -q wheel setuptools
"$tmp/venv/bin/pip" download -q --no-binary :all: --no-deps --no-build-isolation \
    -d "$tmp" "qdldl==$version"
mkdir -p "$dest"
tar xzf "$tmp/qdldl-$version.tar.gz" -C "$dest" --strip-components=1
echo "qdldl $version sources in $dest"
