"""The Python binding's overhead: `morphkit.warp` on a 4096 × 4096 RGB image against the
same library call made from Rust in a warm process (`benchmarks/examples/warp_call.rs`:
control points, `Method::prepare`, `warp_image` into a new image — what the binding runs with
the GIL released), and, for reference, `morphkit warp --stats` (the CLI's timer around the
same call, one call per process, so it pays the process's first use of the thread pool and
the allocator).

    cargo build -p morphkit-cli -p morphkit-benchmarks --example warp_call   # dev profile
    python benchmarks/python_overhead.py [--runs 9] [--method affine]

Both sides must be the same build profile: `maturin develop` (dev profile) against
target/debug/{morphkit,examples/warp_call}, or `maturin develop --release` against the
`--release` builds (`--bin`, `--call`). Each round runs the three in turn (warp_call: a
warm-up call then the timed one; the CLI; Python), --runs rounds after a warm-up round;
checks that the binding's output equals the CLI's; prints each side's best and median and
the ratio python / rust of the bests.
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
    p.add_argument("--call", default=str(ROOT / "target" / "debug" / "examples" / "warp_call"))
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
        # Interleaved (Rust, CLI, Python, Rust, …) so that a change of the machine's load hits
        # every side alike; the first round is a warm-up.
        rust, cli, py = [], [], []
        for k in range(a.runs + 1):
            out = subprocess.run(
                [a.call, "in.png", "src.txt", "dst.txt", a.method, "1"],
                cwd=d, capture_output=True, text=True, check=True,
            ).stdout
            rust_ms = float(out.split()[1])
            out = subprocess.run(
                [a.bin, "warp", "in.png", "--from", "src.txt", "--to", "dst.txt", "--method", a.method, "--stats", "-o", "out.png"],
                cwd=d, capture_output=True, text=True, check=True,
            ).stdout
            cli_ms = float(re.search(r"([0-9.]+) ms", out).group(1))
            # The previous output is freed before the timer starts, as warp_call frees each
            # output after its timer stops (unmapping 48 MiB takes about a millisecond).
            got = None
            t = time.perf_counter()
            got = morphkit.warp(img, src, dst, method=a.method)
            py_ms = (time.perf_counter() - t) * 1e3
            if k:
                rust.append(rust_ms)
                cli.append(cli_ms)
                py.append(py_ms)
        want = morphkit.read_image(d / "out.png")

    assert np.array_equal(got, want), "the binding and the CLI disagree"
    best_rust, best_py = min(rust), min(py)
    med = lambda v: sorted(v)[len(v) // 2]
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()} {platform.release()}, python {platform.python_version()}")
    print(f"{n}x{n} RGB uint8, {a.method}, best of {a.runs}: rust (warm) {best_rust:.1f} ms, python {best_py:.1f} ms, CLI --stats {min(cli):.1f} ms (medians {med(rust):.1f}, {med(py):.1f}, {med(cli):.1f} ms)")
    print(f"ratio python / rust: {best_py / best_rust:.3f} (overhead {100 * (best_py / best_rust - 1):+.1f} %)")


if __name__ == "__main__":
    main()
