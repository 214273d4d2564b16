#!/usr/bin/env bash
# Free-form deformation: morphkit's Bernstein batch kernel (f32, f64) against gmac_rs
# (in-process, Rust) and Blender's Lattice modifier (headless, benchmarks/ffd_blender.py) on
# the same 1M, 5M and 10M random points and the same degree-(3,3,3) lattice, in one run.
# Prints times and ratios (peer time / morphkit time; > 1 means morphkit is faster).
#
#   benchmarks/ffd.sh                 # installs Debian's blender first if missing (as root)
#   BLENDER=none benchmarks/ffd.sh    # without Blender
set -euo pipefail
cd "$(dirname "$0")/.."
. benchmarks/blender.sh
ensure_blender "Blender's Lattice modifier"
echo "== $(date -u '+%Y-%m-%d %H:%M UTC') on $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores"
echo "== load average:$(uptime | sed 's/.*load average://')"
if command -v "${BLENDER:-blender}" >/dev/null; then
  echo "== $("${BLENDER:-blender}" --version 2>/dev/null | head -1)"
fi
cargo bench -q -p morphkit-benchmarks --bench ffd_peers
echo "== load average after:$(uptime | sed 's/.*load average://')"
