"""The Python binding's overhead: `morphkit.warp` on a 4096 × 4096 RGB image against the
same library call from Rust (`morphkit warp --stats`, which times the warp alone: setting it
up and drawing, without reading or writing files).

    python benchmarks/python_overhead.py [--runs 5] [--method affine] [--bin target/debug/morphkit]

Both sides must be the same build profile: `maturin develop` (dev profile) against
target/debug/morphkit, or `maturin develop --release` against target/release/morphkit.
Runs the two sides in turn, --runs times each after a warm-up; prints each side's best and
median and the ratio python / rust of the bests.
"""

import argparse
import platform
import re
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import morphkit

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--size", type=int, default=4096)
    p.add_argument("--method", default="affine")
    p.add_argument("--bin", default=str(ROOT / "target" / "debug" / "morphkit"))
    a = p.parse_args()

    rng = np.random.default_rng(0)
    n = a.size
    # A smooth picture (PNG-encodable quickly) and 40 control points moved by up to 20 px.
    y, x = np.mgrid[0:n, 0:n].astype(np.float32)
    img = np.stack([(x * 0.05) % 256, (y * 0.07) % 256, ((x + y) * 0.03) % 256], axis=-1).astype(np.uint8)
    src = rng.uniform(0.1 * n, 0.9 * n, (40, 2))
    dst = src + rng.uniform(-20, 20, src.shape)

    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        morphkit.write_image(d / "in.png", img)
        for name, pts in [("src.txt", src), ("dst.txt", dst)]:
            (d / name).write_text("".join(f"{float(u)!r} {float(v)!r}\n" for u, v in pts))
        # Interleaved (Rust, Python, Rust, …) so that a change of the machine's load hits
        # both sides alike; the first round is a warm-up.
        rust, py = [], []
        for k in range(a.runs + 1):
            out = subprocess.run(
                [a.bin, "warp", "in.png", "--from", "src.txt", "--to", "dst.txt", "--method", a.method, "--stats", "-o", "out.png"],
                cwd=d, capture_output=True, text=True, check=True,
            ).stdout
            ms = float(re.search(r"([0-9.]+) ms", out).group(1))
            t = time.perf_counter()
            got = morphkit.warp(img, src, dst, method=a.method)
            py_ms = (time.perf_counter() - t) * 1e3
            if k:
                rust.append(ms)
                py.append(py_ms)
        want = morphkit.read_image(d / "out.png")

    assert np.array_equal(got, want), "the binding and the CLI disagree"
    best_rust, best_py = min(rust), min(py)
    med = lambda v: sorted(v)[len(v) // 2]
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()} {platform.release()}, python {platform.python_version()}")
    print(f"{n}x{n} RGB uint8, {a.method}, best of {a.runs}: rust {best_rust:.1f} ms, python {best_py:.1f} ms (medians {med(rust):.1f}, {med(py):.1f} ms)")
    print(f"ratio python / rust: {best_py / best_rust:.3f} (overhead {100 * (best_py / best_rust - 1):+.1f} %)")


if __name__ == "__main__":
    main()
