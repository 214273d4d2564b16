#!/usr/bin/env bash
# Streaming free-form deformation of a mesh larger than one would hold in memory: writes a
# binary PLY grid mesh of N vertices (default 50M, about 2 GB with its 100M triangles), then
# times `morphkit ffd apply` on it under /usr/bin/time -v and prints the peak memory.
#
#   benchmarks/ffd_stream.sh [VERTICES]
set -euo pipefail
cd "$(dirname "$0")/.."
n="${1:-50000000}"
out="$PWD/target/bench-ffd-stream"
mkdir -p "$out"
cargo build --release -q -p morphkit-cli
bin="$PWD/target/release/morphkit"
echo "== $(date -u +%Y-%m-%d) on $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores"
if [ ! -f "$out/grid_$n.ply" ]; then
  python3 - "$n" "$out/grid_$n.ply" <<'PY'
import sys
import numpy as np
n, path = int(sys.argv[1]), sys.argv[2]
side = int(np.sqrt(n))
n = side * side
faces = 2 * (side - 1) ** 2
with open(path, "wb") as f:
    f.write((f"ply\nformat binary_little_endian 1.0\ncomment a {side} x {side} wavy grid\n"
             f"element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n"
             f"element face {faces}\nproperty list uchar int vertex_indices\nend_header\n").encode())
    for j0 in range(0, side, 512):           # rows of vertices, a band at a time
        j = np.arange(j0, min(j0 + 512, side), dtype=np.float32)[:, None]
        i = np.arange(side, dtype=np.float32)[None, :]
        x, y = np.broadcast_to(i / side, (len(j), side)), np.broadcast_to(j / side, (len(j), side))
        z = 0.05 * np.sin(20 * x) * np.cos(20 * y)
        np.stack([x, y, z], axis=-1).astype("<f4").tofile(f)
    rec = np.dtype([("n", "u1"), ("a", "<i4"), ("b", "<i4"), ("c", "<i4")])
    for j0 in range(0, side - 1, 256):       # two triangles per grid square
        j = np.arange(j0, min(j0 + 256, side - 1))[:, None]
        i = np.arange(side - 1)[None, :]
        v = (j * side + i).ravel()
        t = np.empty(2 * len(v), dtype=rec)
        t["n"] = 3
        t["a"][0::2], t["b"][0::2], t["c"][0::2] = v, v + 1, v + side
        t["a"][1::2], t["b"][1::2], t["c"][1::2] = v + 1, v + side + 1, v + side
        t.tofile(f)
PY
fi
ls -la "$out/grid_$n.ply"
cat > "$out/lattice.json" <<'JSON'
{"basis": "bernstein", "origin": [-0.05, -0.05, -0.5], "axes": [[1.1, 0, 0], [0, 1.1, 0], [0, 0, 1]],
 "degree": [3, 3, 3]}
JSON
"$bin" ffd move "$out/lattice.json" --point 1,1,1 --by 0,0,0.3 --point 2,2,2 --by 0.1,0,0.2 -o "$out/moved.json"
/usr/bin/time -v "$bin" ffd apply "$out/grid_$n.ply" --lattice "$out/moved.json" -o "$out/out_$n.ply" 2> "$out/time.txt"
grep -E "Elapsed|Maximum resident" "$out/time.txt"
ls -la "$out/out_$n.ply"
rm -f "$out/out_$n.ply"
