"""Shared fixtures of the Python binding tests: the repository's example inputs, the CLI
built by `cargo test` (MORPHKIT_BIN), and readers for the point files."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "examples" / "data"


def cli_path() -> Path:
    return Path(os.environ.get("MORPHKIT_BIN", ROOT / "target" / "debug" / "morphkit"))


@pytest.fixture(scope="session")
def cli():
    """Runs the real `morphkit` binary; returns the CompletedProcess (exit 0 asserted
    unless check=False)."""
    exe = cli_path()
    if not exe.exists():
        pytest.fail(f"{exe} does not exist: run `cargo build` (./scripts/test does) or set MORPHKIT_BIN")

    def run(*args, cwd=None, check=True):
        p = subprocess.run([str(exe), *map(str, args)], cwd=cwd, capture_output=True, text=True)
        if check:
            assert p.returncode == 0, f"morphkit {args}: {p.stderr}"
        return p

    return run


def read_pts(path) -> np.ndarray:
    """An iBUG .pts file or an "x y" text file as an [n, 2] float64 array."""
    text = Path(path).read_text()
    if "{" in text:
        text = text[text.index("{") + 1 : text.index("}")]
    rows = [l.replace(",", " ").split() for l in text.splitlines() if l.strip()]
    return np.array([[float(x), float(y)] for x, y in rows])


def write_txt(path, pts) -> None:
    """Points as an "x y" text file with every float written exactly (repr)."""
    Path(path).write_text("".join(f"{float(x)!r} {float(y)!r}\n" for x, y in np.asarray(pts, float)))
