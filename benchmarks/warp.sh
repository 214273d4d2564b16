#!/usr/bin/env bash
# Piecewise affine image warp: morphkit against scikit-image, OpenCV's per-triangle
# warpAffine and cv2.remap, on the same photo (scikit-image's astronaut, upscaled) and the
# same 100 control points, in one run. Installs the Python peers into a local virtual
# environment (target/bench-venv). Prints times and ratios (peer / morphkit).
#
#   benchmarks/warp.sh            # 512² and 4096²
#   RUNS=5 benchmarks/warp.sh     # best of 5 (default 3) after a warm-up, for every peer
#                                 # and for morphkit alike
set -euo pipefail
cd "$(dirname "$0")/.."
out="$PWD/target/bench-warp"
venv="$PWD/target/bench-venv"
mkdir -p "$out"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q scikit-image opencv-contrib-python-headless scipy numpy
fi
py="$venv/bin/python"
echo "== $(date -u '+%Y-%m-%d %H:%M UTC') on $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores"
"$py" - "$out" <<'PY'
import sys
from pathlib import Path
import numpy as np
import skimage.data, skimage.io, skimage.transform
out = Path(sys.argv[1])
photo = skimage.data.astronaut()
sizes = [512, 4096]
rng = np.random.default_rng(7)
unit_src = rng.uniform(0.05, 0.95, (100, 2))
unit_move = rng.uniform(-0.01, 0.01, (100, 2))
for size in sizes:
    img = photo if size == 512 else (skimage.transform.resize(photo, (size, size), order=1) * 255).astype(np.uint8)
    skimage.io.imsave(out / f"{size}.png", img, check_contrast=False)
    e = size - 0.5
    m = (size - 1) / 2
    anchors = np.array([[-0.5, -0.5], [m, -0.5], [e, -0.5], [e, m], [e, e], [m, e], [-0.5, e], [-0.5, m]])
    src = np.vstack([unit_src * size, anchors])
    dst = np.vstack([(unit_src + unit_move) * size, anchors])
    np.savetxt(out / f"src_{size}.txt", src)
    np.savetxt(out / f"dst_{size}.txt", dst)
(out / "sizes.txt").write_text(" ".join(map(str, sizes)))
PY
runs="${RUNS:-3}"
echo "== load average:$(uptime | sed 's/.*load average://')"
MORPHKIT_BENCH_RUNS="$runs" MORPHKIT_BENCH_WARP_DIR="$out" cargo bench -q -p morphkit-benchmarks --bench warp_peers
echo
"$py" benchmarks/warp_peers.py "$out" "$runs"
echo "== load average after:$(uptime | sed 's/.*load average://')"
