"""Piecewise affine warp peers, timed on the inputs that warp.sh prepared, with ratios to
morphkit's times from the same run (benchmarks/warp.sh runs both).

Peers (all warp the same image with the same triangulation of the same points, frame anchors
included, bilinear):
- scikit-image: PiecewiseAffineTransform + warp(order=1)
- OpenCV per triangle: warpAffine of each triangle's bounding box + mask (the face-morphing
  tutorials' approach; it leaves seams)
- cv2.remap with the float maps precomputed (only the remap is timed)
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
ours = {row["size"]: row for row in csv.DictReader(open(folder / "morphkit_times.csv"))}
print(f"{'image':<8} {'peer':<34} {'time':>10} {'morphkit':>10} {'ratio':>9}")
for size in (folder / "sizes.txt").read_text().split():
    img = cv2.cvtColor(cv2.imread(str(folder / f"{size}.png")), cv2.COLOR_BGR2RGB)
    src = np.loadtxt(folder / f"src_{size}.txt")
    dst = np.loadtxt(folder / f"dst_{size}.txt")
    tri = Delaunay(dst)
    m = float(ours[size]["warp_alloc_ms"]) / 1e3
    big = int(size) >= 2048
    rows = []
    tform = PiecewiseAffineTransform.from_estimate(dst, src)  # output → input coordinates
    rows.append(("scikit-image PiecewiseAffine+warp", timed(lambda: warp(img, tform, order=1), 1 if big else 3)))
    rows.append(("OpenCV per-triangle warpAffine", timed(lambda: per_triangle(img, src, dst, tri), 3)))
    mx, my = remap_maps(img.shape, src, dst, tri)
    rows.append(("cv2.remap, maps precomputed", timed(lambda: cv2.remap(img, mx, my, cv2.INTER_LINEAR), 10)))
    for name, t in rows:
        print(f"{size + '²':<8} {name:<34} {t * 1e3:>7.1f} ms {m * 1e3:>7.1f} ms {t / m:>8.1f}×")
    # Thin-plate spline peers, against morphkit's TPS time (tolerance 0.1 px, solve included).
    mt = float(ours[size]["tps_ms"]) / 1e3
    tps_rows = []
    if int(size) <= 512:
        from skimage.transform import ThinPlateSplineTransform
        t = ThinPlateSplineTransform.from_estimate(dst, src)
        tps_rows.append(("scikit-image ThinPlateSpline+warp", timed(lambda: warp(img, t, order=1), 1)))
    def opencv_tps():
        shape = cv2.createThinPlateSplineShapeTransformer()
        matches = [cv2.DMatch(i, i, 0) for i in range(len(src))]
        shape.estimateTransformation(dst.reshape(1, -1, 2).astype(np.float32), src.reshape(1, -1, 2).astype(np.float32), matches)
        return shape.warpImage(img)
    if hasattr(cv2, "createThinPlateSplineShapeTransformer"):  # opencv-contrib
        tps_rows.append(("OpenCV ThinPlateSpline warpImage", timed(opencv_tps, 1)))
    for name, t in tps_rows:
        print(f"{size + '²':<8} {name:<34} {t * 1e3:>7.1f} ms {mt * 1e3:>7.1f} ms {t / mt:>8.1f}×")
