#!/usr/bin/env python3
"""Writes bfm_fixture.h5, a tiny file in the Basel Face Model layout (statismo 0.9), with
h5py, i.e. with the HDF5 C library, and bfm_fixture.json beside it: what morphkit's
`face::bfm::import_bfm(.., "mm")` must make of the file, computed here with numpy.

The test `face::bfm::tests::the_h5py_fixture_imports_to_the_values_its_script_wrote` reads
both. It is independent of morphkit's own HDF5 writer, so a misreading shared by that
writer and the reader (a transposed basis, a wrong chunk order, a dtype read as another)
shows up here.

Like the real BFM 2017/2019 files, the file mixes float32 and float64 datasets, has chunked
gzip-compressed datasets (one with the shuffle filter too, and chunks that do not divide
the shape), scalar integer version datasets, uint32 cells, string attributes and content
the import ignores (noiseVariance, catalog, metadata). h5py's default file format (the
oldest compatible one: superblock 0, symbol-table groups, B-tree chunk index) is the one
the HDF5 1.8-era BFM files use.

Regenerate (the output is committed; h5py bundles its own HDF5 library):
    pip install h5py numpy
    python3 crates/morphkit/tests/data/make_bfm_fixture.py
"""

import json
import pathlib

import h5py
import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
N = 5  # vertices
D = 3 * N
TRIANGLES = [[0, 1, 2], [0, 2, 3], [3, 2, 4]]

rng = np.random.default_rng(2019)


def orthonormal(k):
    """A [3n, k] matrix with orthonormal columns (the statismo 0.9 pcaBasis)."""
    q, _ = np.linalg.qr(rng.standard_normal((D, k)))
    return q


# name: (mean, basis [3n, k], eigenvalues, dtypes of mean/basis/variance, basis storage)
GROUPS = {
    # mm, mm² (exact in float32, so σ is exact)
    "shape": (
        50.0 + 10.0 * rng.standard_normal(D),
        orthonormal(3),
        np.array([9.0, 4.0, 1.0]),
        ("f4", "f4", "f8"),
        dict(chunks=(4, 2), compression="gzip", compression_opts=9),
    ),
    # RGB in [0, 1]
    "color": (
        0.5 + 0.05 * rng.standard_normal(D),
        orthonormal(2),
        np.array([0.0016, 0.0004]),
        ("f8", "f8", "f4"),
        {},
    ),
    # mm offsets from the shape
    "expression": (
        rng.standard_normal(D),
        orthonormal(2),
        np.array([0.25, 0.0625]),
        ("f4", "f8", "f8"),
        dict(chunks=(7, 1), compression="gzip", compression_opts=4, shuffle=True),
    ),
}


def main():
    path = HERE / "bfm_fixture.h5"
    stored = {}
    with h5py.File(path, "w") as f:
        f.attrs["note"] = "morphkit test fixture in the Basel Face Model layout"
        v = f.create_group("version")
        v["majorVersion"] = np.int32(0)
        v["minorVersion"] = np.int32(9)
        for name, (mean, basis, variance, dtypes, basis_storage) in GROUPS.items():
            g = f.create_group(name)
            m = g.create_group("model")
            m.create_dataset("mean", data=mean.astype(dtypes[0]))
            m.create_dataset("pcaBasis", data=basis.astype(dtypes[1]), **basis_storage)
            m.create_dataset("pcaVariance", data=variance.astype(dtypes[2]))
            m.create_dataset("noiseVariance", data=np.float32(1e-3))
            r = g.create_group("representer")
            r.attrs["name"] = "morphkit fixture"
            r.attrs["datasetType"] = "POLYGON_MESH"
            # points [3, n]: the x row, the y row, the z row (of the shape mean)
            shape_mean = GROUPS["shape"][0]
            r.create_dataset("points", data=shape_mean.reshape(N, 3).T.astype("f8"))
            if name == "shape":
                r.create_dataset("cells", data=np.array(TRIANGLES, dtype="u4").T)
            # What the file holds, exactly, as float64.
            stored[name] = (
                m["mean"][()].astype("f8"),
                m["pcaBasis"][()].astype("f8"),
                m["pcaVariance"][()].astype("f8"),
            )
        f.create_group("catalog").create_dataset("MorphableModel", data=np.arange(3))
        meta = f.create_group("metadata")
        meta.create_dataset("configuration", data="{'fixture': true}", dtype=h5py.string_dtype())

    with h5py.File(path, "r") as f:
        assert f["shape/model/pcaBasis"].chunks == (4, 2)
        assert f["shape/model/pcaBasis"].compression == "gzip"
        assert f["expression/model/pcaBasis"].shuffle
        dtypes = {
            p: str(f[p].dtype)
            for g in GROUPS
            for p in (f"{g}/model/mean", f"{g}/model/pcaBasis", f"{g}/model/pcaVariance")
        }

    expected = {"file": path.name, "units": "mm", "vertices": N, "triangles": TRIANGLES}
    expected["dtypes"] = dtypes
    for name, (mean, basis, variance) in stored.items():
        order = np.argsort(-variance, kind="stable")
        expected[name] = {
            "mean": mean.tolist(),
            "sigma": np.sqrt(variance[order]).tolist(),
            # component-major: row j is the unit eigenvector of the j-th largest eigenvalue
            "basis": basis[:, order].T.tolist(),
        }
    # The import folds the expression mean into the shape mean.
    expected["shape"]["mean"] = (stored["shape"][0] + stored["expression"][0]).tolist()
    expected["expression"]["mean"] = [0.0] * D

    # One face: S = μ_shape + μ_expression + Σ αᵢσᵢuᵢ + Σ γⱼτⱼeⱼ, T = μ_color + Σ βᵢρᵢcᵢ.
    coeffs = {"shape": [1.0, -0.5, 2.0], "color": [0.3, -1.0], "expression": [0.7, -1.0]}

    def offset(name):
        _, basis, variance = stored[name]
        return basis @ (np.array(coeffs[name]) * np.sqrt(variance))

    positions = stored["shape"][0] + stored["expression"][0] + offset("shape") + offset("expression")
    colors = stored["color"][0] + offset("color")
    assert 0.0 < colors.min() and colors.max() < 1.0  # no clamping
    expected["coefficients"] = coeffs
    expected["face"] = {
        "positions": positions.reshape(N, 3).tolist(),
        "colors": colors.reshape(N, 3).tolist(),
    }
    (HERE / "bfm_fixture.json").write_text(json.dumps(expected, indent=1) + "\n")
    print(f"wrote {path} ({path.stat().st_size} bytes) and bfm_fixture.json")


if __name__ == "__main__":
    main()
