#!/usr/bin/env bash
# Delaunay triangulation: morphkit against delaunator and spade (Rust, in-process) and
# scipy.spatial.Delaunay (Qhull, Python), on the same points in one run. Prints times and
# ratios (peer time / morphkit time; > 1 means morphkit is faster).
#
#   benchmarks/delaunay.sh            # full sizes (1M points): a few minutes
#   MORPHKIT_BENCH_SCALE=10 benchmarks/delaunay.sh   # a tenth of the sizes
set -euo pipefail
cd "$(dirname "$0")/.."
out="$PWD/target/bench-delaunay"
rm -rf "$out"
echo "== $(date -u +%Y-%m-%d) on $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores"
MORPHKIT_BENCH_EXPORT="$out" cargo bench -q -p morphkit-benchmarks --bench delaunay_peers
if python3 -c 'import scipy, numpy' 2>/dev/null; then
  echo
  python3 benchmarks/delaunay_scipy.py "$out"
else
  echo "(scipy not installed: pip install scipy numpy to add scipy/Qhull to the table)"
fi
