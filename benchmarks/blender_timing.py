"""The timing loop the Blender benchmark scripts share (ffd_blender.py, cage_blender.py).

`time_evaluations(obj, n, runs)` times the evaluation of `obj`'s modifier stack: per run,
the object's data is tagged for re-evaluation, then the depsgraph update plus `foreach_get`
of the evaluated mesh's n vertex coordinates is timed with time.perf_counter; the best of
`runs` after one warm-up. Returns (coordinates of the last run as array('f'), best total,
best depsgraph update, best foreach_get, the list of totals), in seconds.
"""

import array
import time

import bpy


def time_evaluations(obj, n, runs):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    depsgraph.update()
    out = array.array("f", bytes(12 * n))
    best = best_eval = best_get = float("inf")
    times = []
    for run in range(runs + 1):
        obj.update_tag(refresh={"DATA"})
        t0 = time.perf_counter()
        depsgraph.update()
        evaluated = obj.evaluated_get(depsgraph).data
        t1 = time.perf_counter()
        evaluated.vertices.foreach_get("co", out)
        t2 = time.perf_counter()
        if run > 0:  # run 0 is the warm-up
            times.append(t2 - t0)
            best = min(best, t2 - t0)
            best_eval = min(best_eval, t1 - t0)
            best_get = min(best_get, t2 - t1)
    assert len(evaluated.vertices) == n, "the evaluated mesh has a different vertex count"
    return out, best, best_eval, best_get, times
