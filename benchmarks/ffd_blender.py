"""Blender's Lattice modifier on the points and lattice that `ffd_peers` writes.

    blender -b --factory-startup --python benchmarks/ffd_blender.py -- POINTS.bin OUT.bin

POINTS.bin (little-endian), written by benchmarks/benches/ffd_peers.rs:
    b"MKFFD001", u32 n, u32 cu, u32 cv, u32 cw (control points per axis),
    cu*cv*cw*3 f64 control-point displacements in morphkit's order (index (i*cv + j)*cw + k,
    i along x), then n*3 f32 point coordinates. The lattice's rest box is the unit cube.

Builds a mesh object of n vertices (no faces) and a Lattice object of cu x cv x cw points
around the unit cube, moves its points by the displacements, adds a Lattice modifier and
times the modifier's evaluation: depsgraph update of the evaluated mesh plus `foreach_get` of
its coordinates, best of 3 after one warm-up, with time.perf_counter. Blender start-up and the
mesh construction are not timed.

Blender's lattice interpolation types are linear, cardinal, Catmull-Rom and B-spline; none
is Bernstein, so this is run with KEY_BSPLINE (Blender's default) and is a different map from
morphkit's and gmac_rs's Bernstein FFD: a time comparison only.

Prints one line `BLENDER_FFD n=... best_s=... eval_s=... get_s=... runs=T1,T2,T3 version=...`
(seconds; eval = depsgraph update, get = foreach_get) and writes the
deformed coordinates of the last run to OUT.bin (n*3 f32).
"""

import array
import os
import struct
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_timing import time_evaluations  # noqa: E402

# Best of RUNS after one warm-up; ffd_peers passes its own count so every peer gets the same.
RUNS = int(os.environ.get("MORPHKIT_BENCH_RUNS", "5"))


def main():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    if len(argv) != 2:
        raise SystemExit("usage: blender -b --python ffd_blender.py -- POINTS.bin OUT.bin")
    points_path, out_path = argv
    with open(points_path, "rb") as f:
        data = f.read()
    if data[:8] != b"MKFFD001":
        raise SystemExit(f"{points_path}: not a ffd_peers points file")
    n, cu, cv, cw = struct.unpack_from("<4I", data, 8)
    offset = 24
    ncp = cu * cv * cw
    disp = struct.unpack_from(f"<{ncp * 3}d", data, offset)
    offset += ncp * 3 * 8
    coords = array.array("f")
    coords.frombytes(data[offset : offset + n * 12])
    if sys.byteorder != "little":
        coords.byteswap()
    del data
    assert len(coords) == 3 * n

    # Empty scene (factory start-up has a cube, a camera and a light).
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    scene = bpy.context.scene

    # The mesh: n loose vertices.
    mesh = bpy.data.meshes.new("points")
    mesh.vertices.add(n)
    mesh.vertices.foreach_set("co", coords)
    mesh.update()
    obj = bpy.data.objects.new("points", mesh)
    scene.collection.objects.link(obj)

    # The lattice: cu x cv x cw points. Blender lays the rest points out evenly in the lattice
    # object's space (for 4 points, -1.5 ... 1.5 per axis); the object's scale and location map
    # that box onto the unit cube, and the displacements are divided by the scale.
    lat = bpy.data.lattices.new("lattice")
    lat.points_u, lat.points_v, lat.points_w = cu, cv, cw
    for axis in "uvw":
        setattr(lat, f"interpolation_type_{axis}", "KEY_BSPLINE")
    lat.use_outside = False
    lo = [min(p.co[c] for p in lat.points) for c in range(3)]
    hi = [max(p.co[c] for p in lat.points) for c in range(3)]
    scale = [1.0 / (hi[c] - lo[c]) for c in range(3)]
    lat_obj = bpy.data.objects.new("lattice", lat)
    lat_obj.scale = scale
    lat_obj.location = [-lo[c] * scale[c] for c in range(3)]
    scene.collection.objects.link(lat_obj)
    # Blender's point order: u fastest (index u + cu*(v + cv*w)), u along the object's x.
    counts = (cu, cv, cw)
    for w in range(cw):
        for v in range(cv):
            for u in range(cu):
                p = lat.points[u + cu * (v + cv * w)]
                rest = p.co
                for c, q in enumerate((u, v, w)):
                    expect = lo[c] + q / (counts[c] - 1) * (hi[c] - lo[c])
                    assert abs(rest[c] - expect) < 1e-6, (u, v, w, rest)
                q = 3 * ((u * cv + v) * cw + w)
                p.co_deform = [rest[c] + disp[q + c] / scale[c] for c in range(3)]

    mod = obj.modifiers.new("lattice", "LATTICE")
    mod.object = lat_obj

    out, best, best_eval, best_get, times = time_evaluations(obj, n, RUNS)
    moved = max(abs(a - b) for a, b in zip(out[: 3 * 10000], coords[: 3 * 10000]))
    if moved == 0.0:
        raise SystemExit("the evaluated mesh is not deformed: the modifier did not run")
    with open(out_path, "wb") as f:
        if sys.byteorder != "little":
            out.byteswap()
        out.tofile(f)
    print(
        f"BLENDER_FFD n={n} best_s={best:.6f} eval_s={best_eval:.6f} get_s={best_get:.6f} "
        f"runs={','.join(f'{t:.4f}' for t in times)} version={bpy.app.version_string}",
        flush=True,
    )


main()
