"""The face model, attribute directions, landmarks and the photo fit."""

import numpy as np
import pytest

import morphkit
from conftest import DATA, read_pts


@pytest.fixture(scope="module")
def model():
    return morphkit.FaceModel.load(DATA / "face_model.safetensors")


def test_model_samples_instances_and_projects(model):
    assert model.num_vertices == 468 and model.num_components[:2] == (8, 8)
    assert model.triangles.shape == (898, 3)
    c = model.sample(seed=7, sigma=1.0)
    assert np.array_equal(c["shape"], model.sample(seed=7)["shape"])
    assert not np.array_equal(c["shape"], model.sample(seed=8)["shape"])
    v, col = model.instance(c["shape"], c["color"])
    mean, _ = model.instance()
    assert v.shape == (468, 3) and col.shape == (468, 3)
    assert np.abs(v - mean).max() > 0.01
    p = model.project(v, col, prior=0.0)
    # Recovered to within the model file's float32 storage (coefficients differ by ~1
    # between faces).
    assert np.abs(p["shape"] - c["shape"]).max() < 0.01
    assert np.abs(p["color"] - c["color"]).max() < 0.05
    assert p["rms_distance"] < 1e-3 * np.ptp(v, axis=0).max()
    with pytest.raises(morphkit.InputError):
        model.instance(shape=np.ones(9))
    with pytest.raises(morphkit.InputError, match="missing.safetensors"):
        morphkit.FaceModel.load(DATA / "missing.safetensors")


def test_attribute_direction_finds_a_planted_direction(model):
    faces, labels = [], []
    for k in range(40):
        c = model.sample(seed=100 + k)
        label = float(k % 4)
        shape = c["shape"].copy()
        shape[0] = label  # the label is the first shape coefficient
        v, col = model.instance(shape, c["color"])
        faces.append((v, col))
        labels.append(label)
    a = morphkit.attribute_direction(model, faces, labels, "planted")
    assert a["faces"] == 40 and a["attribute"] == "planted"
    sc = a["shape_coefficients"]
    # The planted component's slope is 1; the others are noise of the 40 random faces.
    assert abs(sc[0] - 1.0) < 0.2 and np.abs(sc[1:]).max() < 0.5, sc
    with pytest.raises(morphkit.InputError, match="2 faces but 1 labels"):
        morphkit.attribute_direction(model, faces[:2], labels[:1])


def test_landmarks_equal_the_example_file():
    img = morphkit.read_image(DATA / "grace_hopper.jpg")
    faces = morphkit.landmarks(img)
    assert len(faces) == 1
    pts = faces[0]["points"]
    assert pts.shape == (468, 2)
    # examples/data/grace_hopper_468.pts is `morphkit landmarks` on the same photo (two decimals).
    assert np.abs(pts - read_pts(DATA / "grace_hopper_468.pts")).max() <= 0.006
    assert morphkit.landmarks(np.zeros((64, 64, 3), np.uint8)) == []


def test_fit_to_a_photo(model):
    img = morphkit.read_image(DATA / "grace_hopper.jpg")
    pts = read_pts(DATA / "grace_hopper_468.pts")
    quick = morphkit.fit(model, img, landmarks=pts, stage="landmarks")
    assert quick["vertices"].shape == (468, 3)
    assert quick["landmark_rms_px"] < 20, quick["landmark_rms_px"]
    steps = []
    full = morphkit.fit(model, img, landmarks=pts, iterations=2, progress=steps.append)
    assert sum(steps) == 2
    assert np.isfinite(full["photometric_rms"])
    # The camera projects the fitted face's landmark vertices to the error the fit reports.
    cam = full["camera"]
    assert cam["model"] == "orthographic" and cam["scale"] > 0
    r = cam["rotation"]
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-9)
    x = full["vertices"][full["landmark_vertices"]]
    h = np.c_[x, np.ones(len(x))] @ cam["matrix"].T
    uv = h[:, :2] / h[:, 2:]
    rms = np.sqrt(np.mean(np.sum((uv - pts) ** 2, axis=1)))
    assert abs(rms - full["landmark_rms_px"]) < 1e-6 * max(1.0, rms), (rms, full["landmark_rms_px"])
    light = full["illumination"]
    assert len(light["ambient"]) == 3 and len(light["lights"]) >= 1
    assert full["texture"].shape == (468, 3) and full["texture"].dtype == np.float32
    assert full["texture_from_photo"].shape == (468,)
    assert [s["name"] for s in full["stages"]][0] == "landmarks"
    assert "texture_map" not in full
    mapped = morphkit.fit(model, img, landmarks=pts, stage="landmarks", texture_map_size=64)
    assert mapped["texture_map"].shape == (64, 64, 3)
    assert 0.0 <= mapped["texture_map"].min() and mapped["texture_map"].max() <= 1.5
    with pytest.raises(morphkit.InputError, match=r"texture map size 0: expected 1 to 8192"):
        morphkit.fit(model, img, landmarks=pts, stage="landmarks", texture_map_size=0)
    # Without landmarks they are found in the photo: the same fit as with the found points.
    auto = morphkit.fit(model, img, stage="landmarks")
    given = morphkit.fit(model, img, landmarks=morphkit.landmarks(img)[0]["points"], stage="landmarks")
    assert np.array_equal(auto["shape"], given["shape"])
    with pytest.raises(morphkit.InputError, match="5 landmarks"):
        morphkit.fit(model, img, landmarks=pts[:5], stage="landmarks")
    with pytest.raises(morphkit.InputError, match="no face|No face|face"):
        morphkit.fit(model, np.zeros((64, 64, 3), np.uint8), stage="landmarks")


def test_render_with_a_fitted_camera_draws_the_face_where_the_camera_projects_it(model):
    img = morphkit.read_image(DATA / "grace_hopper.jpg")
    pts = read_pts(DATA / "grace_hopper_468.pts")
    fit = morphkit.fit(model, img, landmarks=pts, stage="landmarks")
    cam = fit["camera"]
    v, t = fit["vertices"], model.triangles
    h, w = img.shape[:2]
    out = morphkit.render(v, t, width=w, height=h, camera=cam, cull=False)
    # Every vertex's projection (the camera's 3 × 4 matrix) lies on the drawn face, and the
    # drawn face's box is the projected vertices' box (to a pixel).
    uv = (np.c_[v, np.ones(len(v))] @ cam["matrix"].T)[:, :2]
    covered = out["triangle"] != np.iinfo(np.uint32).max
    ys, xs = np.nonzero(covered)
    assert abs(xs.min() - uv[:, 0].min()) <= 1.5 and abs(xs.max() - uv[:, 0].max()) <= 1.5
    assert abs(ys.min() - uv[:, 1].min()) <= 1.5 and abs(ys.max() - uv[:, 1].max()) <= 1.5
    inside = np.round(uv).astype(int)
    assert covered[inside[:, 1], inside[:, 0]].mean() > 0.95
    # It does not frame the mesh: a framed render of the same mesh covers other pixels.
    framed = morphkit.render(v, t, width=w, height=h, cull=False)
    assert (framed["triangle"] != np.iinfo(np.uint32).max).sum() != covered.sum()
    for bad, message in [
        ({**cam, "scale": 0}, '"scale" must be a number > 0'),
        ({k: x for k, x in cam.items() if k != "rotation"}, 'no "rotation"'),
        ({**cam, "model": "fisheye"}, "camera model 'fisheye'"),
        ("front", "expected the \"camera\" dict"),
    ]:
        with pytest.raises(morphkit.InputError, match=message):
            morphkit.render(v, t, camera=bad)


def test_a_failing_progress_callback_raises_its_error(model):
    img = morphkit.read_image(DATA / "grace_hopper.jpg")
    pts = read_pts(DATA / "grace_hopper_468.pts")

    def boom(n):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        morphkit.fit(model, img, landmarks=pts, iterations=1, progress=boom)


def test_a_model_built_from_arrays_equals_the_clis(cli, tmp_path):
    cli("face", "synth", "--count", 12, "--seed", 3, "--subdivisions", 0, "-o", tmp_path / "faces")
    files = sorted((tmp_path / "faces").glob("face_*.ply"))
    meshes = [morphkit.read_mesh(f) for f in files]
    cli("face", "build", tmp_path / "faces", "--components", 6, "-o", tmp_path / "cli.safetensors")
    seen = []
    built = morphkit.FaceModel.build(
        [m["vertices"] for m in meshes], meshes[0]["triangles"], colors=[m["colors"] for m in meshes], components=6,
        progress=seen.append,
    )
    assert seen == [1] * 12
    assert built.num_vertices == 468 and built.num_components[:2] == (6, 6)
    assert built.landmarks == list(range(468)) and built.units == "cm"
    built.save(tmp_path / "py.safetensors")
    a = morphkit.FaceModel.load(tmp_path / "py.safetensors")
    b = morphkit.FaceModel.load(tmp_path / "cli.safetensors")
    for seed in range(3):
        c = b.sample(seed=seed)
        for x, y in zip(a.instance(c["shape"], c["color"]), b.instance(c["shape"], c["color"])):
            # (The same PCA in two processes: equal to rounding, not necessarily bit for bit.)
            assert np.allclose(x, y, rtol=1e-6, atol=1e-9)
    # Every face of the training set is the mean plus its own coefficients (all 11 kept).
    full = morphkit.FaceModel.build([m["vertices"] for m in meshes], meshes[0]["triangles"], align=False)
    p = full.project(meshes[4]["vertices"])
    assert np.abs(full.instance(p["shape"])[0] - meshes[4]["vertices"]).max() < 1e-4
    with pytest.raises(morphkit.InputError, match="not both"):
        morphkit.FaceModel.build([m["vertices"] for m in meshes], meshes[0]["triangles"], components=2, variance=0.9)
    with pytest.raises(morphkit.InputError, match="12 faces but 2 colour arrays"):
        morphkit.FaceModel.build([m["vertices"] for m in meshes], meshes[0]["triangles"], colors=[meshes[0]["colors"]] * 2)
    with pytest.raises(morphkit.InputError, match="empty"):
        morphkit.FaceModel.build([], meshes[0]["triangles"])
    with pytest.raises(morphkit.InputError):
        morphkit.FaceModel.build([meshes[0]["vertices"], meshes[1]["vertices"][:-1]], meshes[0]["triangles"])


def test_synthetic_faces_and_the_bfm_import_equal_the_clis(cli, tmp_path):
    got = morphkit.synth_faces(count=3, seed=5, subdivisions=0)
    cli("face", "synth", "--count", 3, "--seed", 5, "--subdivisions", 0, "-o", tmp_path / "faces")
    assert got["attributes"] == ["weight", "masculinity", "smile"]
    rows = (tmp_path / "faces" / "labels.csv").read_text().splitlines()[1:]
    assert np.allclose(got["labels"], [[float(x) for x in r.split(",")[1:]] for r in rows], atol=1e-9)
    for k, f in enumerate(sorted((tmp_path / "faces").glob("face_*.ply"))):
        m = morphkit.read_mesh(f)
        assert np.abs(got["faces"][k] - m["vertices"]).max() < 1e-5
        assert np.abs(got["colors"][k] - m["colors"]).max() < 1e-2
        assert np.array_equal(got["triangles"], m["triangles"])
    with pytest.raises(morphkit.InputError, match="subdivisions 6"):
        morphkit.synth_faces(count=1, subdivisions=6)
    bfm = DATA / "bfm_fixture.h5"
    cli("face", "import-bfm", bfm, "--units", "cm", "-o", tmp_path / "bfm.safetensors")
    a = morphkit.FaceModel.import_bfm(bfm, units="cm")
    b = morphkit.FaceModel.load(tmp_path / "bfm.safetensors")
    assert a.num_components == b.num_components and a.units == "cm"
    c = b.sample(seed=1)
    for x, y in zip(a.instance(c["shape"], c["color"], c["expression"]), b.instance(c["shape"], c["color"], c["expression"])):
        assert np.abs(x - y).max() < 1e-5
    with pytest.raises(morphkit.InputError):
        morphkit.FaceModel.import_bfm(DATA / "points.csv")


def test_edit_moves_a_face_as_the_cli_does(cli, tmp_path):
    faces = tmp_path / "faces"
    cli("face", "synth", "--count", 16, "--seed", 2, "--subdivisions", 0, "-o", faces)
    cli("face", "build", faces, "-o", tmp_path / "m.safetensors")
    cli("face", "attribute", tmp_path / "m.safetensors", "--labels", faces / "labels.csv", "--column", "smile", "-o", tmp_path / "smile.json")
    cli("face", "edit", tmp_path / "m.safetensors", "--attribute", tmp_path / "smile.json", "--amount", 2, "-o", tmp_path / "smiling.ply")
    model = morphkit.FaceModel.load(tmp_path / "m.safetensors")
    got = model.edit(tmp_path / "smile.json", 2.0)
    want = morphkit.read_mesh(tmp_path / "smiling.ply")
    assert np.abs(got["vertices"] - want["vertices"]).max() < 1e-5
    assert np.abs(got["colors"] - want["colors"]).max() < 1e-2
    # The dict of attribute_direction moves the face the same way as its file.
    rows = [r.split(",") for r in (faces / "labels.csv").read_text().splitlines()[1:]]
    meshes = [morphkit.read_mesh(faces / r[0]) for r in rows]
    d = morphkit.attribute_direction(model, [(m["vertices"], m["colors"]) for m in meshes], [float(r[3]) for r in rows], "smile")
    again = model.edit(d, 2.0)
    assert np.abs(again["vertices"] - got["vertices"]).max() < 1e-9
    mean = model.instance()[0]
    assert np.abs(model.edit(d, 0.0)["vertices"] - mean).max() < 1e-12
    moved = model.edit(d, 1.5, shape=got["shape"])
    assert np.allclose(moved["shape"], got["shape"] + 1.5 * d["shape_coefficients"][: len(got["shape"])])
    with pytest.raises(morphkit.InputError, match="not finite"):
        model.edit(d, float("nan"))
    with pytest.raises(morphkit.InputError, match='no "shape"'):
        model.edit({k: v for k, v in d.items() if k != "shape"}, 1.0)
    with pytest.raises(morphkit.InputError, match=r"shape\[3\] is not finite"):
        model.edit({**d, "shape": np.where(np.arange(len(d["shape"])) == 3, np.inf, d["shape"])}, 0.0)
    # The statistics of the labels are not needed to move a face.
    slim = {k: d[k] for k in ["shape", "color", "shape_coefficients", "color_coefficients"]}
    assert np.abs(model.edit(slim, 2.0)["vertices"] - got["vertices"]).max() < 1e-9


def test_composite_draws_a_layer_over_a_photo():
    rng = np.random.default_rng(8)
    photo = rng.integers(0, 256, (40, 60, 3), dtype=np.uint8)
    layer = np.zeros((40, 60, 4), np.uint8)
    layer[10:30, 20:40] = [200, 100, 50, 255]
    out = morphkit.composite(photo, layer, feather_px=0)
    assert out.shape == (40, 60, 3) and out.dtype == np.uint8
    assert np.array_equal(out[10:30, 20:40], np.broadcast_to([200, 100, 50], (20, 20, 3)))
    outside = np.ones((40, 60), bool)
    outside[10:30, 20:40] = False
    assert np.array_equal(out[outside], photo[outside])
    # Feathered: the layer's edge blends into the photo, its middle stays the layer.
    soft = morphkit.composite(photo, layer, feather_px=6)
    assert np.array_equal(soft[20, 30], [200, 100, 50])
    assert not np.array_equal(soft[10:30, 20:40], out[10:30, 20:40])
    assert np.array_equal(soft[outside], photo[outside])
    grey = morphkit.composite(photo[:, :, 0], layer, feather_px=0)
    assert np.array_equal(grey[0, 0], [photo[0, 0, 0]] * 3)
    with pytest.raises(morphkit.InputError, match="RGBA"):
        morphkit.composite(photo, layer[:, :, :3])
    with pytest.raises(morphkit.InputError, match="same size"):
        morphkit.composite(photo[:20], layer)
    with pytest.raises(morphkit.InputError, match="feather_px -1"):
        morphkit.composite(photo, layer, feather_px=-1)
    with pytest.raises(morphkit.InputError, match="grey with alpha"):
        morphkit.composite(photo[:, :, :2], layer)
    # A feather far past the image's size is as a whole-image blur, and quick.
    assert morphkit.composite(photo, layer, feather_px=1e12).shape == (40, 60, 3)
