"""Piecewise affine warp peers, timed on the inputs that warp.sh prepared, with ratios to
morphkit's times from the same run (benchmarks/warp.sh runs both).

Peers (all warp the same image with the same triangulation of the same points, frame anchors
included, bilinear):
- scikit-image: PiecewiseAffineTransform + warp(order=1)
- OpenCV per triangle: warpAffine of each triangle's bounding box + mask (the face-morphing
  tutorials' approach; it leaves seams)
- cv2.remap with the maps precomputed (only the remap is timed): float maps (CV_32FC1) and
  OpenCV's fixed-point maps from cv2.convertMaps (CV_16SC2, its fastest path for reused
  maps), each into a new output (ratio to morphkit's allocating warp) and into a preallocated
  `dst` (ratio to morphkit's warp into a preallocated image)

Every peer, like morphkit, is timed best of RUNS (argv[2], default 3; warp.sh passes the
count it gave the Rust bench) after one warm-up run. Thread counts are printed per row:
scikit-image runs on one thread, OpenCV on cv2.getNumThreads(), morphkit on the rayon pool
size it wrote to morphkit_times.csv.
"""
import csv
import sys
import time
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial import Delaunay
from skimage.transform import PiecewiseAffineTransform, warp


def timed(fn, runs):
    """Best of `runs` after one warm-up run (the same for every peer and for morphkit)."""
    fn()
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def per_triangle(img, src, dst, tri):
    out = np.zeros_like(img)
    for simplex in tri.simplices:
        s = src[simplex].astype(np.float32)
        d = dst[simplex].astype(np.float32)
        x, y, w, h = cv2.boundingRect(d)
        if w == 0 or h == 0:
            continue
        d_local = d - np.float32([x, y])
        m = cv2.getAffineTransform(s, d_local)
        patch = cv2.warpAffine(img, m, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101)
        mask = np.zeros((h, w), np.uint8)
        cv2.fillConvexPoly(mask, np.int32(np.round(d_local)), 1)
        region = out[y:y + h, x:x + w]
        hh, ww = region.shape[:2]
        region[mask[:hh, :ww] > 0] = patch[:hh, :ww][mask[:hh, :ww] > 0]
    return out


def remap_maps(shape, src, dst, tri):
    h, w = shape[:2]
    ys, xs = np.mgrid[0:h, 0:w]
    pts = np.column_stack([xs.ravel(), ys.ravel()]).astype(np.float64)
    simplex = tri.find_simplex(pts)
    t = tri.transform[simplex]
    b = np.einsum("ijk,ik->ij", t[:, :2, :], pts - t[:, 2, :])
    bary = np.column_stack([b, 1 - b.sum(axis=1)])
    corners = src[tri.simplices[simplex]]
    mapped = np.einsum("ij,ijk->ik", bary, corners)
    mapped[simplex < 0] = -1
    return mapped[:, 0].reshape(h, w).astype(np.float32), mapped[:, 1].reshape(h, w).astype(np.float32)


folder = Path(sys.argv[1])
RUNS = int(sys.argv[2]) if len(sys.argv) > 2 else 3
ours = {row["size"]: row for row in csv.DictReader(open(folder / "morphkit_times.csv"))}
cv_threads = cv2.getNumThreads()
print(f"best of {RUNS} after a warm-up, every peer; OpenCV {cv2.__version__} on {cv_threads} threads")
print(
    f"{'image':<8} {'peer':<46} {'threads':>7} {'time':>10} {'morphkit':>22} {'ratio':>9}"
)
for size in (folder / "sizes.txt").read_text().split():
    img = cv2.cvtColor(cv2.imread(str(folder / f"{size}.png")), cv2.COLOR_BGR2RGB)
    src = np.loadtxt(folder / f"src_{size}.txt")
    dst = np.loadtxt(folder / f"dst_{size}.txt")
    tri = Delaunay(dst)
    row = ours[size]
    threads = row.get("threads", "?")
    if row.get("runs") and int(row["runs"]) != RUNS:
        print(f"warning: morphkit was timed best of {row['runs']}, the peers best of {RUNS}")
    alloc = (float(row["warp_alloc_ms"]) / 1e3, f"{float(row['warp_alloc_ms']):.1f} ms (new image)")
    into = (float(row["warp_ms"]) / 1e3, f"{float(row['warp_ms']):.1f} ms (preallocated)")
    rows = []
    tform = PiecewiseAffineTransform.from_estimate(dst, src)  # output → input coordinates
    rows.append(("scikit-image PiecewiseAffine+warp", 1, timed(lambda: warp(img, tform, order=1), RUNS), alloc))
    rows.append(("OpenCV per-triangle warpAffine + mask", cv_threads, timed(lambda: per_triangle(img, src, dst, tri), RUNS), alloc))
    mx, my = remap_maps(img.shape, src, dst, tri)
    fixed = cv2.convertMaps(mx, my, cv2.CV_16SC2)
    out = np.empty_like(img)
    for maps, kind in (((mx, my), "float maps"), (fixed, "fixed-point maps (convertMaps)")):
        rows.append((f"cv2.remap, {kind}", cv_threads, timed(lambda: cv2.remap(img, *maps, cv2.INTER_LINEAR), RUNS), alloc))
        rows.append((f"cv2.remap, {kind}, into dst", cv_threads, timed(lambda: cv2.remap(img, *maps, cv2.INTER_LINEAR, dst=out), RUNS), into))
    # Thin-plate spline peers, against morphkit's TPS time (tolerance 0.1 px, solve included).
    tps = (float(row["tps_ms"]) / 1e3, f"{float(row['tps_ms']):.1f} ms (TPS, new image)")
    if int(size) <= 512:
        from skimage.transform import ThinPlateSplineTransform
        t = ThinPlateSplineTransform.from_estimate(dst, src)
        rows.append(("scikit-image ThinPlateSpline+warp", 1, timed(lambda: warp(img, t, order=1), RUNS), tps))
    def opencv_tps():
        shape = cv2.createThinPlateSplineShapeTransformer()
        matches = [cv2.DMatch(i, i, 0) for i in range(len(src))]
        shape.estimateTransformation(dst.reshape(1, -1, 2).astype(np.float32), src.reshape(1, -1, 2).astype(np.float32), matches)
        return shape.warpImage(img)
    if hasattr(cv2, "createThinPlateSplineShapeTransformer"):  # opencv-contrib
        rows.append(("OpenCV ThinPlateSpline warpImage", cv_threads, timed(opencv_tps, RUNS), tps))
    for name, peer_threads, t, (m, label) in rows:
        print(
            f"{size + '²':<8} {name:<46} {peer_threads:>7} {t * 1e3:>7.1f} ms "
            f"{label:>22} {t / m:>8.1f}×"
        )
    print(f"{'':<8} (morphkit: {threads} threads)")
