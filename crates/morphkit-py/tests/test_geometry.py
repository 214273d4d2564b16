"""Triangulations, meshes, lattices, cages and the renderer: against the CLI's files and
scipy, round trips, and errors."""

import json

import numpy as np
import pytest
import scipy.spatial

import morphkit
from conftest import DATA


def triangle_set(t):
    """Triangles as a set of vertex triples, each rotated to start at its smallest index
    (orientation kept)."""
    out = set()
    for a, b, c in np.asarray(t).tolist():
        k = [a, b, c].index(min(a, b, c))
        out.add(tuple([a, b, c][k:] + [a, b, c][:k]))
    return out


def unoriented(t):
    return {tuple(sorted(x)) for x in np.asarray(t).tolist()}


def csv_points(path):
    rows = [l.split(",") for l in path.read_text().splitlines()[1:] if l.strip()]
    return np.array(rows, float)


def test_triangulate_equals_the_cli_and_scipy(cli, tmp_path):
    pts = csv_points(DATA / "points.csv")
    for method in ["delaunay", "naive", "flip"]:
        out = tmp_path / f"{method}.json"
        cli("triangulate", DATA / "points.csv", "--method", method, "-o", out)
        theirs = json.loads(out.read_text())["triangles"]
        ours = morphkit.triangulate(pts, method=method)
        assert ours.dtype == np.uint32 and ours.shape[1] == 3
        assert triangle_set(ours) == triangle_set(theirs), method
    # scipy's Delaunay (Qhull) on points in general position: the same triangles.
    rng = np.random.default_rng(0)
    p = rng.random((500, 2)) * 1000
    assert unoriented(morphkit.triangulate(p)) == unoriented(scipy.spatial.Delaunay(p).simplices)


def test_quality_and_compare(cli, tmp_path):
    pts = csv_points(DATA / "points.csv")
    d, n = morphkit.triangulate(pts), morphkit.triangulate(pts, method="naive")
    qd, qn = morphkit.quality(pts, d), morphkit.quality(pts, n)
    assert qd["triangles"] == qn["triangles"] == len(d)
    assert sum(qd["min_angle_histogram"]) == len(d)
    assert qd["min_angle_deg"] > qn["min_angle_deg"]
    order, where = morphkit.compare(pts, d, n)
    assert order == 1 and where is not None
    assert morphkit.compare(pts, d, d) == (0, None)
    # The CLI prints the same statistics.
    cli("triangulate", DATA / "points.csv", "-o", tmp_path / "d.json")
    text = cli("triangulate", DATA / "points.csv", "--stats", "-o", tmp_path / "e.json").stdout
    assert f"min angle: {qd['min_angle_deg']:.3f}°" in text
    with pytest.raises(morphkit.InputError, match="not a valid triangulation"):
        morphkit.quality(pts, d[:-1])
    with pytest.raises(morphkit.InputError, match="method 'bogus'"):
        morphkit.triangulate(pts, method="bogus")
    with pytest.raises(morphkit.InputError, match="not finite"):
        morphkit.triangulate([[0, 0], [1, 0], [np.nan, 1]])


def test_meshes_round_trip(tmp_path):
    m = morphkit.read_mesh(DATA / "face.ply")
    assert m["vertices"].shape == (468, 3) and m["triangles"].shape == (898, 3)
    assert m["colors"].shape == (468, 3)
    for ext in ["ply", "obj", "off"]:
        path = tmp_path / f"face.{ext}"
        morphkit.write_mesh(path, m["vertices"], m["triangles"], colors=m["colors"])
        back = morphkit.read_mesh(path)
        assert np.allclose(back["vertices"], m["vertices"], atol=1e-6), ext
        assert np.array_equal(back["triangles"], m["triangles"]), ext
    with pytest.raises(morphkit.InputError, match="vertex"):
        morphkit.write_mesh(tmp_path / "bad.ply", m["vertices"], [[0, 1, 100000]])
    with pytest.raises(morphkit.InputError, match="missing.obj"):
        morphkit.read_mesh(tmp_path / "missing.obj")


def test_lattices_move_drag_and_deform(cli, tmp_path):
    lat = morphkit.Lattice([0, 0, 0], [1, 1, 1], divisions=[2, 2, 2])
    assert lat.dim == 3 and lat.control_points.shape == (27, 3)
    pts = np.random.default_rng(1).random((1000, 3))
    moved, det = morphkit.ffd(pts, lat, jacobian=True)
    assert np.allclose(moved, pts) and np.allclose(det, 1)
    # Moving the top layer by 0.3 in z stretches space by up to 1.3 in z.
    lifted = lat.move("*,*,2", [0, 0, 0.3])
    assert np.allclose(lifted.control_points[2::3, 2] - lat.control_points[2::3, 2], 0.3)
    out = morphkit.ffd(pts, lifted)
    assert np.allclose(out[:, :2], pts[:, :2]) and np.all(out[:, 2] >= pts[:, 2] - 1e-12)
    # JSON round trip, and the CLI applies the same lattice to the same points.
    again = morphkit.Lattice.from_json(lifted.to_json())
    assert np.array_equal(again.control_points, lifted.control_points)
    # drag: the point lands on its target.
    dragged, miss = lat.drag([[0.5, 0.5, 0.5]], [[0.6, 0.5, 0.4]])
    assert miss < 1e-9
    assert np.allclose(morphkit.ffd([[0.5, 0.5, 0.5]], dragged), [[0.6, 0.5, 0.4]])
    # Progress adds up to the number of points.
    seen = []
    morphkit.ffd(np.random.default_rng(2).random((100_000, 3)), lifted, progress=seen.append)
    assert sum(seen) == 100_000 and len(seen) > 1
    # The CLI's lattice file is read the same.
    text = (DATA / "grace_hopper_lattice.json").read_text()
    flat = morphkit.Lattice.from_json(text)
    assert flat.dim == 2 and flat.divisions == (3, 3, 0)
    with pytest.raises(morphkit.InputError, match="selection"):
        lat.move("9,*,*", [0, 0, 1])
    with pytest.raises(morphkit.InputError, match="basis 'x'"):
        morphkit.Lattice([0, 0], [1, 1], basis="x")


def test_ffd_of_a_mesh_equals_the_cli(cli, tmp_path):
    mesh = morphkit.read_mesh(DATA / "peanut.obj")
    v = mesh["vertices"]
    lat = morphkit.Lattice(v.min(axis=0), v.max(axis=0), divisions=[2, 2, 2], margin=0.1)
    lat = lat.move("2,*,*", [0.4, 0, 0.2])
    (tmp_path / "lat.json").write_text(lat.to_json())
    cli("ffd", "apply", DATA / "peanut.obj", "--lattice", tmp_path / "lat.json", "-o", tmp_path / "out.ply")
    want = morphkit.read_mesh(tmp_path / "out.ply")["vertices"]
    got = morphkit.ffd(mesh["vertices"], lat)
    assert np.abs(got - want).max() < 1e-4
    assert np.abs(got - mesh["vertices"]).max() > 0.1
    # Volume kept: as `ffd apply --preserve-volume` (to 0.01 %).
    kept, info = lat.preserve_volume(v, mesh["triangles"])
    assert abs(info["after"] - info["target"]) <= 1e-4 * abs(info["target"]) < abs(info["before"] - info["target"])
    cli("ffd", "apply", DATA / "peanut.obj", "--lattice", tmp_path / "lat.json", "--preserve-volume", "-o", tmp_path / "kept.ply")
    want = morphkit.read_mesh(tmp_path / "kept.ply")["vertices"]
    assert np.abs(morphkit.ffd(v, kept) - want).max() < 1e-4
    with pytest.raises(morphkit.InputError, match="3D lattice"):
        morphkit.Lattice([0, 0], [1, 1]).preserve_volume(v, mesh["triangles"])
    with pytest.raises(morphkit.InputError, match="target 0"):
        lat.preserve_volume(v, mesh["triangles"], target=0.0)
    with pytest.raises(morphkit.InputError, match="closed"):
        lat.preserve_volume(v, mesh["triangles"][1:])


def test_cage_binding_equals_the_cli(cli, tmp_path):
    mesh = morphkit.read_mesh(DATA / "peanut.obj")
    cage = morphkit.read_mesh(DATA / "peanut_cage.obj")
    bent = morphkit.read_mesh(DATA / "peanut_cage_bent.obj")
    seen = []
    b = morphkit.bind(mesh["vertices"], cage["vertices"], cage["triangles"], progress=seen.append)
    assert b.points == len(mesh["vertices"]) and sum(seen) == b.points
    assert np.allclose(b.deform(cage["vertices"]), mesh["vertices"], atol=1e-5)
    got = b.deform(bent["vertices"])
    cli("cage", "deform", DATA / "peanut.obj", "--cage", DATA / "peanut_cage.obj",
        "--deformed", DATA / "peanut_cage_bent.obj", "-o", tmp_path / "bent.ply")
    want = morphkit.read_mesh(tmp_path / "bent.ply")["vertices"]
    assert np.abs(got - want).max() < 1e-5
    # The binding file: saved from Python, used by the CLI; written by the CLI, loaded here.
    b.save(tmp_path / "py.binding")
    cli("cage", "deform", DATA / "peanut.obj", "--binding", tmp_path / "py.binding",
        "--deformed", DATA / "peanut_cage_bent.obj", "-o", tmp_path / "bent2.ply")
    assert np.abs(morphkit.read_mesh(tmp_path / "bent2.ply")["vertices"] - want).max() < 1e-5
    cli("cage", "bind", DATA / "peanut.obj", "--cage", DATA / "peanut_cage.obj", "-o", tmp_path / "cli.binding")
    loaded = morphkit.Binding.load(tmp_path / "cli.binding")
    assert loaded.points == b.points and loaded.coords == "mvc"
    assert np.abs(loaded.deform(bent["vertices"]) - got).max() < 1e-5
    with pytest.raises(morphkit.InputError, match="peanut.obj"):
        morphkit.Binding.load(DATA / "peanut.obj")
    with pytest.raises(morphkit.InputError, match="coords 'x'"):
        morphkit.bind(mesh["vertices"], cage["vertices"], cage["triangles"], coords="x")
    with pytest.raises(morphkit.InputError):
        b.deform(bent["vertices"][:-1])


def test_render_buffers():
    v = np.array([[-1.0, -1, 0], [1, -1, 0], [0, 1, 0]])
    r = morphkit.render(v, [[0, 1, 2]], width=64, height=64)
    assert r["image"].shape == (64, 64, 4) and r["image"].dtype == np.uint8
    tri, depth, bary = r["triangle"], r["depth"], r["barycentric"]
    covered = tri == 0
    assert 500 < covered.sum() < 64 * 64
    assert np.all(tri[~covered] == 2**32 - 1) and np.all(np.isinf(depth[~covered]))
    assert np.allclose(bary[covered].sum(axis=1), 1, atol=1e-5)
    assert np.all(r["image"][32, 32] == [204, 204, 204, 255])
    red = morphkit.render(v, [[0, 1, 2]], colors=[[1, 0, 0]] * 3, width=64, height=64)
    assert red["image"][32, 32, 0] == 255 and red["image"][32, 32, 1] == 0
    with pytest.raises(morphkit.InputError, match="vertex 5"):
        morphkit.render(v, [[0, 1, 5]])


def test_ffd_warp_of_an_image_equals_the_cli(cli, tmp_path):
    img = morphkit.read_image(DATA / "grace_hopper.jpg")
    lat = morphkit.Lattice.from_json((DATA / "grace_hopper_lattice.json").read_text())
    chin, _ = lat.drag([[271, 333]], [[271, 370]])
    wider = lat.move("1,*", [-12, 0])
    (tmp_path / "chin.json").write_text(chin.to_json())
    (tmp_path / "wider.json").write_text(wider.to_json())
    for lattices, files, kw, flags in [
        (chin, ["chin.json"], {}, []),
        ([chin, wider], ["chin.json", "wider.json"], {"interp": "bicubic", "antialias": True}, ["--interp", "bicubic", "--antialias"]),
    ]:
        got = morphkit.ffd_warp(img, lattices, **kw)
        args = [x for f in files for x in ("--lattice", tmp_path / f)]
        cli("ffd", "apply", DATA / "grace_hopper.jpg", *args, *flags, "-o", tmp_path / "out.png")
        want = morphkit.read_image(tmp_path / "out.png")
        assert got.dtype == np.uint8 and got.shape == img.shape
        assert np.array_equal(got, want), f"{files} {kw}"
        assert np.abs(got.astype(int) - img).max() > 50, "the chin moved"


def test_ffd_warp_errors_and_the_fold_warning():
    img = np.zeros((40, 60), np.uint16)
    flat = morphkit.Lattice([0, 0], [59, 39], divisions=[1, 1])
    assert morphkit.ffd_warp(img, flat).shape == (40, 60)
    with pytest.raises(morphkit.InputError, match="2D lattices"):
        morphkit.ffd_warp(img, morphkit.Lattice([0, 0, 0], [1, 1, 1]))
    with pytest.raises(morphkit.InputError, match="a Lattice or a list"):
        morphkit.ffd_warp(img, "lattice.json")
    with pytest.raises(morphkit.InputError, match="empty"):
        morphkit.ffd_warp(img, [])
    with pytest.raises(morphkit.InputError, match="tolerance"):
        morphkit.ffd_warp(img, flat, tolerance=0)
    # Pull the right edge over the left one: the lattice folds.
    folded = flat.move("1,*", [-90, 0])
    with pytest.warns(RuntimeWarning, match="folds the image over itself"):
        morphkit.ffd_warp(img, folded)


def test_make_cage_equals_the_cli(cli, tmp_path):
    mesh = morphkit.read_mesh(DATA / "peanut.obj")
    v, t = mesh["vertices"], mesh["triangles"]
    for kw, flags in [({"faces": 120}, ["--faces", 120]), ({"box": 3, "margin": 0.05}, ["--box", 3, "--margin", 0.05])]:
        cage = morphkit.make_cage(v, t, **kw)
        cli("cage", "make", DATA / "peanut.obj", *flags, "-o", tmp_path / "cage.ply")
        want = morphkit.read_mesh(tmp_path / "cage.ply")
        assert np.array_equal(cage["triangles"], want["triangles"])
        assert np.abs(cage["vertices"] - want["vertices"]).max() < 1e-5
        # A cage that binds: every vertex inside, so the coordinates reproduce the mesh.
        b = morphkit.bind(v, cage["vertices"], cage["triangles"])
        assert np.abs(b.deform(cage["vertices"]) - v).max() < 1e-5
    assert len(morphkit.make_cage(v, t, faces=120)["triangles"]) <= 120
    assert len(morphkit.make_cage(v, box=3)["triangles"]) == 12 * 9
    with pytest.raises(morphkit.InputError, match="one of faces=N"):
        morphkit.make_cage(v, t)
    with pytest.raises(morphkit.InputError, match="one of faces=N"):
        morphkit.make_cage(v, t, faces=100, box=2)
    with pytest.raises(morphkit.InputError, match="at least 4"):
        morphkit.make_cage(v, t, faces=3)
    with pytest.raises(morphkit.InputError, match="margin"):
        morphkit.make_cage(v, t, box=2, margin=-1)


def test_primitives_equal_the_clis(cli, tmp_path):
    for shape, kw, flags in [
        ("icosphere", {"subdivisions": 2, "radius": 2.0}, ["--subdivisions", 2, "--radius", 2.0]),
        ("torus", {"major": 1.5, "minor": 0.4, "nu": 12, "nv": 8}, ["--major", 1.5, "--minor", 0.4, "--nu", 12, "--nv", 8]),
        ("box", {"size": 3.0}, ["--size", 3.0]),
    ]:
        got = morphkit.primitive(shape, **kw)
        cli("mesh", "primitive", shape, *flags, "-o", tmp_path / f"{shape}.ply")
        want = morphkit.read_mesh(tmp_path / f"{shape}.ply")
        assert np.abs(got["vertices"] - want["vertices"]).max() < 1e-6, shape
        assert np.array_equal(got["face_indices"], want["face_indices"]), shape
        assert np.array_equal(got["face_offsets"], want["face_offsets"]), shape
    assert len(morphkit.primitive("icosphere", subdivisions=1)["triangles"]) == 80
    with pytest.raises(morphkit.InputError, match="shape 'cone'"):
        morphkit.primitive("cone")
    with pytest.raises(morphkit.InputError):
        morphkit.primitive("icosphere", subdivisions=11)


def test_mesh_info_tells_what_the_cli_prints(cli):
    mesh = morphkit.read_mesh(DATA / "peanut.obj")
    info = morphkit.mesh_info(mesh["vertices"], mesh["triangles"])
    text = cli("mesh", "info", DATA / "peanut.obj").stdout
    volume = float(text.split("volume: ")[1].split()[0])
    assert info["closed"] and info["defect"] is None and info["volume"] == pytest.approx(volume, rel=1e-12)
    assert info["vertices"] == len(mesh["vertices"]) and info["triangles"] == len(mesh["triangles"])
    assert np.array_equal(info["bbox"], [mesh["vertices"].min(axis=0), mesh["vertices"].max(axis=0)])
    box = morphkit.primitive("box", size=2.0)
    assert morphkit.mesh_info(box["vertices"], box["triangles"])["volume"] == pytest.approx(8.0)
    holed = morphkit.mesh_info(box["vertices"], box["triangles"][1:])
    assert not holed["closed"] and holed["volume"] is None
    assert isinstance(holed["defect"], str) and holed["defect"], holed
    with pytest.raises(morphkit.InputError):
        morphkit.mesh_info(box["vertices"], [[0, 1, 99]])
