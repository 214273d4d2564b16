"""Time scipy.spatial.Delaunay (Qhull) on the inputs that `delaunay_peers` exported, and print
the ratio to morphkit's time from the same run. Called by benchmarks/delaunay.sh."""
import csv
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial import Delaunay

folder = Path(sys.argv[1])
rows = list(csv.DictReader(open(folder / "times.csv")))
print(f"{'input':<20} {'morphkit':>12} {'scipy/Qhull':>12} {'×scipy':>9}")
for row in rows:
    pts = np.fromfile(folder / row["file"], dtype="<f8").reshape(-1, 2)
    runs = 1 if len(pts) >= 500_000 else 3
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        tri = Delaunay(pts)
        best = min(best, time.perf_counter() - start)
    ours = float(row["morphkit_ms"])
    print(f"{row['name']:<20} {ours:>9.1f} ms {best * 1e3:>9.1f} ms {best * 1e3 / ours:>8.2f}×  ({len(tri.simplices)} triangles)")
