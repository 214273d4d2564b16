"""Blender's Mesh Deform modifier on the Stanford dragon with the cage `cage_peers` wrote,
and the combined table (morphkit's numbers from its CSV, Blender's from this run, ratios).

    blender -b --factory-startup --python benchmarks/cage_blender.py -- \
        DRAGON.ply CAGE_REST.obj CAGE_DEFORMED.obj MORPHKIT.csv DRAGON_MVC.bin [PRECISIONS]

Inputs (written by benchmarks/benches/cage_peers.rs into target/bench-cage/, see its doc):
the dragon PLY, the 98-vertex box cage at rest and deformed (OBJ, the same vertex order),
morphkit's CSV, and the dragon as morphkit's mean value binding deformed it (n * 3 f32 LE).

Steps: imports the dragon (`bpy.ops.import_mesh.ply`, not timed) and builds the cage object
from the OBJ's `v`/`f` lines (so its vertex order is morphkit's). For each bind precision in
PRECISIONS (comma-separated, default 5 = Blender's default), adds a Mesh Deform modifier (not
dynamic) and times `bpy.ops.object.meshdeform_bind` once, then moves the cage's vertices to the deformed cage
and times the evaluation: depsgraph update of the dragon plus `foreach_get` of its evaluated
vertex coordinates, best of RUNS after one warm-up (time.perf_counter), the dragon's data
tagged for re-evaluation before each run. Mesh Deform is harmonic-coordinate-like, not mean
value coordinates, so its difference from morphkit's result is printed for information.

Prints `BLENDER_CAGE n=... bind_s=... best_s=... eval_s=... get_s=... runs=... version=...`,
then the table. Ratios are Blender time / morphkit time (> 1: morphkit is faster), both
measured in this run: the table has no row for a peer that was not run (issue 6's reference
numbers for Blender and a numpy MVC are not timings of this run, so they get no ratio).
"""

import array
import csv
import math
import os
import sys
import time

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blender_timing import time_evaluations  # noqa: E402

# Best of RUNS after one warm-up: the same count as cage_peers.rs gives morphkit (its RUNS).
RUNS = 10


def load():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                verts.append(tuple(float(c) for c in parts[1:4]))
            elif parts[0] == "f":
                faces.append(tuple(int(c.split("/")[0]) - 1 for c in parts[1:]))
    return verts, faces


def load_scene(dragon_path, rest_path, deformed_path):
    """The dragon and the rest cage as objects, and the deformed cage's vertices."""
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    scene = bpy.context.scene
    bpy.ops.import_mesh.ply(filepath=dragon_path)
    dragon = [o for o in scene.objects if o.type == "MESH"][0]
    n = len(dragon.data.vertices)
    rest = array.array("f", bytes(12 * n))
    dragon.data.vertices.foreach_get("co", rest)

    verts, faces = read_obj(rest_path)
    moved, moved_faces = read_obj(deformed_path)
    assert moved_faces == faces and len(moved) == len(verts), "the two cages differ in topology"
    cage_mesh = bpy.data.meshes.new("cage")
    cage_mesh.from_pydata(verts, [], faces)
    cage_mesh.update()
    cage = bpy.data.objects.new("cage", cage_mesh)
    scene.collection.objects.link(cage)
    # The dragon must lie inside the cage: a check that the importer kept morphkit's axes.
    lo = [min(v[c] for v in verts) for c in range(3)]
    hi = [max(v[c] for v in verts) for c in range(3)]
    for c in range(3):
        coords = rest[c::3]
        assert lo[c] < min(coords) and max(coords) < hi[c], f"dragon outside the cage along axis {c}"
    return dragon, cage, rest, verts, moved


def blender_run(dragon, cage, rest, verts, moved, mvc_path, precision):
    """Puts the cage back at rest, binds at `precision`, deforms; returns the timings."""
    n = len(rest) // 3
    view_layer = bpy.context.view_layer
    cage_mesh = cage.data
    cage_mesh.vertices.foreach_set("co", array.array("f", [c for v in verts for c in v]))
    cage_mesh.update()
    for m in list(dragon.modifiers):
        dragon.modifiers.remove(m)
    mod = dragon.modifiers.new("MeshDeform", "MESH_DEFORM")
    mod.object = cage
    mod.precision = precision
    view_layer.objects.active = dragon
    dragon.select_set(True)
    bind_load = load()
    t0 = time.perf_counter()
    bpy.ops.object.meshdeform_bind(modifier=mod.name)
    bind = time.perf_counter() - t0
    if not mod.is_bound:
        raise SystemExit("meshdeform_bind did not bind")

    flat = array.array("f", [c for v in moved for c in v])
    cage_mesh.vertices.foreach_set("co", flat)
    cage_mesh.update()
    eval_load = load()
    out, best, best_eval, best_get, times = time_evaluations(dragon, n, RUNS)

    diag = math.sqrt(sum((max(rest[c::3]) - min(rest[c::3])) ** 2 for c in range(3)))
    moved_by = max(
        math.dist(out[3 * i : 3 * i + 3], rest[3 * i : 3 * i + 3]) for i in range(0, n, 7)
    )
    if moved_by == 0.0:
        raise SystemExit("the evaluated dragon is not deformed: the modifier did not run")
    diff = None
    mvc = array.array("f")
    with open(mvc_path, "rb") as f:
        mvc.frombytes(f.read())
    if sys.byteorder != "little":
        mvc.byteswap()
    if len(mvc) == 3 * n:
        d = [math.dist(out[3 * i : 3 * i + 3], mvc[3 * i : 3 * i + 3]) for i in range(n)]
        diff = (max(d) / diag, sum(d) / n / diag)
    return {
        "precision": precision,
        "n": n,
        "bind_s": bind,
        "bind_load": bind_load,
        "best_s": best,
        "eval_s": best_eval,
        "get_s": best_get,
        "eval_load": eval_load,
        "runs": ",".join(f"{t:.4f}" for t in times),
        "moved": moved_by / diag,
        "diff": diff,
    }


def table(rows, runs):
    def ratio(peer, ours):
        return f"{peer / ours:.1f}" if ours > 0 else "–"

    print()
    print(
        "morphkit (this run; load = 1-minute load average at the time; peak = VmHWM while "
        "binding and deforming, the mesh included):"
    )
    print(
        "| case | vertices | coords | bind | load | deformation | into a reused buffer | load "
        "| reproduction error | peak memory |"
    )
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        if not r["bind_s"]:  # bound compressed only (MORPHKIT_CAGE_LARGE=compressed)
            continue
        print(
            f"| {r['case']} | {int(r['vertices']):,} | {r['coords']} | {float(r['bind_s']):.2f} s "
            f"| {r['bind_load']} | {float(r['deform_ms']):.1f} ms | {float(r['deform_into_ms']):.1f} ms "
            f"| {r['deform_load']} | {float(r['check']):.1e} | {r['peak_mib']} MiB |"
        )
    for r in rows:
        if r["sparse_ms"]:
            print(
                f"{r['case']} {r['coords']} sparsified (tol 1e-3): {float(r['sparse_weights']):.1f} "
                f"weights per point, deformation {float(r['sparse_ms']):.1f} ms, error bound "
                f"{float(r['sparse_bound']):.1e} of the diagonal"
            )
    for r in rows:
        if r.get("compressed_ms"):
            print(
                f"{r['case']} {r['coords']} compressed: bind {float(r['compressed_bind_s']):.2f} s, "
                f"{float(r['compressed_mb']):.0f} MB, deformation {float(r['compressed_ms']):.1f} ms "
                f"(load {r['compressed_load']}), error bound {float(r['compressed_bound']):.1e} of "
                f"the diagonal, max deviation from dense {r['compressed_dev']}, peak "
                f"{r['compressed_peak_mib']} MiB"
            )
    dragon = {r["coords"]: r for r in rows if r["case"] == "dragon"}
    peers = [
        (f"Blender {bpy.app.version_string} Mesh Deform, precision {b['precision']} (this run)",
         b["bind_s"], f"{b['bind_load']:.2f}", b["best_s"], f"{b['eval_load']:.2f}")
        for b in runs
    ]
    mvc, green = dragon.get("mvc"), dragon.get("green")
    print()
    print(
        "Peers on the dragon (437,645 vertices, the same 98-vertex cage); × = peer time / "
        "morphkit time (> 1: morphkit is faster), against morphkit's MVC and Green rows above:"
    )
    print("| peer | bind | load | evaluation | load | × bind MVC | × eval MVC | × bind Green | × eval Green |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, bind, bl, ev, el in peers:
        cells = []
        for r in (mvc, green):
            if r is None:
                cells += ["–", "–"]
            else:
                cells += [ratio(bind, float(r["bind_s"])), ratio(ev * 1e3, float(r["deform_ms"]))]
        print(f"| {name} | {bind:.1f} s | {bl} | {ev * 1e3:.0f} ms | {el} | " + " | ".join(cells) + " |")
    print("Targets (issue 6): MVC bind < 3 s, each deformation < 30 ms.")


def main():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    if len(argv) not in (5, 6):
        raise SystemExit(
            "usage: blender -b --python cage_blender.py -- DRAGON.ply CAGE_REST.obj "
            "CAGE_DEFORMED.obj MORPHKIT.csv DRAGON_MVC.bin [PRECISION[,PRECISION...]]"
        )
    dragon_path, rest_path, deformed_path, csv_path, mvc_path = argv[:5]
    precisions = [int(p) for p in argv[5].split(",")] if len(argv) == 6 else [5]
    with open(csv_path) as f:
        rows = list(csv.DictReader(f))
    scene = load_scene(dragon_path, rest_path, deformed_path)
    runs = []
    for precision in precisions:
        b = blender_run(*scene, mvc_path, precision)
        runs.append(b)
        diff = b["diff"]
        print(
            f"BLENDER_CAGE n={b['n']} bind_s={b['bind_s']:.3f} best_s={b['best_s']:.4f} "
            f"eval_s={b['eval_s']:.4f} get_s={b['get_s']:.4f} runs={b['runs']} "
            f"precision={precision} bind_load={b['bind_load']:.2f} eval_load={b['eval_load']:.2f} "
            f"version={bpy.app.version_string}",
            flush=True,
        )
        print(
            f"Blender precision {precision}: largest vertex displacement {b['moved']:.3f} of the "
            "diagonal; difference from "
            + (
                f"morphkit's MVC result: max {diff[0]:.1e}, mean {diff[1]:.1e} of the diagonal "
                "(Mesh Deform is a different map)"
                if diff
                else "morphkit's MVC result not compared (different vertex count)"
            ),
            flush=True,
        )
    table(rows, runs)
    sys.stdout.flush()
    os._exit(0)  # skip Blender's slow teardown of the scene


main()
