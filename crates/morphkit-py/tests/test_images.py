"""Image warps, morphs and averages: against the CLI on the same input (byte-equal), against
scikit-image's piecewise affine warp, dtypes, shapes, strides and the GIL."""

import threading

import numpy as np
import pytest
import skimage.transform

import morphkit
from conftest import DATA, read_pts, write_txt

PHOTO = DATA / "grace_hopper.jpg"
SRC = DATA / "grace_hopper.pts"
DST = DATA / "grace_hopper_smile.pts"


@pytest.fixture(scope="module")
def photo():
    return morphkit.read_image(PHOTO)


@pytest.mark.parametrize(
    "method, extra",
    [
        ("affine", []),
        ("tps", ["--interp", "bicubic", "--outside", "transparent"]),
        ("mls-rigid", ["--outside", "anchor"]),
        ("mls-similarity", ["--antialias"]),
    ],
)
def test_warp_equals_the_cli_byte_for_byte(cli, tmp_path, photo, method, extra):
    out = tmp_path / "out.png"
    cli("warp", PHOTO, "--from", SRC, "--to", DST, "--method", method, *extra, "-o", out)
    want = morphkit.read_image(out)
    kw = {}
    if "--interp" in extra:
        kw["interp"] = extra[extra.index("--interp") + 1]
    if "--outside" in extra:
        kw["outside"] = extra[extra.index("--outside") + 1]
    kw["antialias"] = "--antialias" in extra
    got = morphkit.warp(photo, read_pts(SRC), read_pts(DST), method=method, **kw)
    assert got.dtype == want.dtype and got.shape == want.shape
    assert np.array_equal(got, want), f"{(got != want).sum()} samples differ"
    # The warp did something (the test can fail).
    assert not np.array_equal(got[..., :3], photo)


def test_cage_warp_equals_the_cli(cli, tmp_path, photo):
    cage, bent = DATA / "grace_hopper_cage.txt", DATA / "grace_hopper_cage_bent.txt"
    for coords, outside in [("mvc", None), ("green", "keep")]:
        out = tmp_path / f"{coords}.png"
        args = ["--coords", coords] + (["--outside", outside] if outside else [])
        cli("warp", PHOTO, "--cage", cage, "--to-cage", bent, *args, "-o", out)
        got = morphkit.cage_warp(photo, read_pts(cage), read_pts(bent), coords=coords, outside=outside)
        assert np.array_equal(got, morphkit.read_image(out)), coords


def test_piecewise_affine_equals_scikit_image_inside_the_hull():
    rng = np.random.default_rng(3)
    h, w = 120, 160
    img = rng.random((h, w, 3)).astype(np.float32)
    src = rng.uniform([20, 20], [w - 20, h - 20], (12, 2))
    dst = src + rng.normal(0, 3, src.shape)
    got = morphkit.warp(img, src, dst, outside="transparent")
    assert got.shape == (h, w, 4) and got.dtype == np.float32
    # scikit-image: the transform maps output (dst) coordinates to input (src) ones, over the
    # Delaunay triangulation of dst, as ours.
    t = skimage.transform.PiecewiseAffineTransform.from_estimate(dst, src)
    assert t
    want = skimage.transform.warp(img.astype(np.float64), t, order=1, mode="edge")
    inside = got[..., 3] == 1.0
    # Away from the hull's edge (where the two differ in which pixel centres count as in).
    from scipy.ndimage import binary_erosion

    inside = binary_erosion(inside, iterations=2)
    assert inside.sum() > 2000
    diff = np.abs(got[..., :3] - want)[inside]
    # Within the float32 rounding of the sample positions on a noise image (a pixel of
    # another triangle's map would be off by ~0.3).
    assert diff.max() < 1e-3 and diff.mean() < 1e-4, (diff.max(), diff.mean())


def test_every_dtype_gives_the_same_warp():
    rng = np.random.default_rng(1)
    u8 = rng.integers(0, 256, (50, 70), dtype=np.uint8)
    src = [[10, 10], [60, 12], [35, 40], [20, 30]]
    dst = [[12, 9], [58, 14], [36, 38], [22, 31]]
    a = morphkit.warp(u8, src, dst, interp="nearest")
    b = morphkit.warp(u8.astype(np.uint16) * 257, src, dst, interp="nearest")
    c = morphkit.warp(u8.astype(np.float32) / 255, src, dst, interp="nearest")
    assert a.shape == (50, 70) and a.dtype == np.uint8
    assert b.dtype == np.uint16 and c.dtype == np.float32
    assert np.array_equal(a.astype(np.uint16) * 257, b)
    assert np.array_equal(a.astype(np.float32) / 255, c)
    assert not np.array_equal(a, u8)
    # Bilinear: float32 is the unrounded value of the 8-bit one (whose fixed-point kernel
    # rounds its weights too: within 1.5 levels, 0.5 on average).
    d = morphkit.warp(u8, src, dst)
    e = morphkit.warp(u8.astype(np.float32), src, dst)
    assert np.abs(d - e).max() <= 1.5 and np.abs(d - e).mean() <= 0.5


def test_strided_inputs_equal_their_contiguous_copies():
    rng = np.random.default_rng(2)
    big = rng.integers(0, 256, (100, 140, 3), dtype=np.uint8)
    src = np.asfortranarray([[10.0, 10], [60, 12], [35, 40], [20, 30]])
    dst = np.array([[12.0, 9, 0], [58, 14, 0], [36, 38, 0], [22, 31, 0]])[:, :2]
    for view in [big[::2, ::2], big[:, ::-1], big[10:60, 5:75], big.transpose(1, 0, 2)[:50, :70], np.asfortranarray(big)]:
        assert not view.flags.c_contiguous
        got = morphkit.warp(view, src, dst)
        assert np.array_equal(got, morphkit.warp(np.ascontiguousarray(view), src, dst))


def test_a_read_only_contiguous_input_is_left_as_it_was_and_the_result_is_new_memory():
    # (warp and cage_warp read a C-contiguous array where it is; this checks what a user can
    # see of that: read-only arrays work, the input is unchanged, the result is its own.)
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
    before = img.copy()
    img.flags.writeable = False
    src = [[10.0, 10], [60, 12], [35, 40], [20, 30]]
    dst = [[12.0, 9], [58, 14], [36, 38], [22, 31]]
    cage = [[5.0, 5], [70, 5], [70, 50], [5, 50]]
    moved = [[8.0, 5], [70, 9], [66, 50], [5, 46]]
    for out in [morphkit.warp(img, src, dst), morphkit.cage_warp(img, cage, moved)]:
        assert not np.shares_memory(out, img)
        assert out.flags.c_contiguous and out.flags.writeable
    assert np.array_equal(img, before)
    assert np.array_equal(morphkit.warp(img, src, dst), morphkit.warp(before, src, dst))


@pytest.mark.parametrize(
    "image, message",
    [
        (np.zeros((10, 10), np.int32), "int32; expected a numpy array of uint8, uint16 or float32"),
        (np.zeros((10, 10, 5), np.uint8), "expected [height, width] or [height, width, channels]"),
        (np.zeros((10,), np.uint8), "shape [10]"),
        (np.zeros((0, 10, 3), np.uint8), "empty"),
        ([[1, 2], [3, 4]], "expected a numpy array of uint8"),
    ],
)
def test_bad_images_raise_input_error(image, message):
    with pytest.raises(morphkit.InputError, match=None) as e:
        morphkit.warp(image, [[1, 1], [5, 1], [3, 4]], [[1, 1], [5, 1], [3, 4]])
    assert message in str(e.value)
    assert isinstance(e.value, ValueError)


def test_bad_points_and_options_raise_the_library_message():
    img = np.zeros((20, 30), np.uint8)
    tri = [[1, 1], [25, 2], [12, 15]]
    cases = [
        ((img, tri, tri[:2]), {}, "3 source points but 2 destination points"),
        ((img, [[1, 1, 1]], [[1, 1, 1]]), {}, "src: shape [1, 3]; expected [n, 2]"),
        ((img, tri, tri), {"method": "bogus"}, "method 'bogus'"),
        ((img, tri, tri), {"tolerance": 0}, "tolerance 0"),
        ((img, tri, [[1, 1], [1, 1], [3, 3]]), {}, "repeats destination point 0"),
        ((img, [["a", 1]] * 3, tri), {}, "src: not an array of numbers"),
    ]
    for args, kw, message in cases:
        with pytest.raises(morphkit.InputError) as e:
            morphkit.warp(*args, **kw)
        assert message in str(e.value), (message, str(e.value))


def test_the_gil_is_released_during_a_warp():
    # While one thread is inside a long warp, another must run Python code: with the GIL
    # held for the call, the counter could not advance between the two flags.
    rng = np.random.default_rng(4)
    img = rng.integers(0, 256, (1500, 1500, 3), dtype=np.uint8)
    src = rng.uniform(100, 1400, (40, 2))
    dst = src + rng.normal(0, 5, src.shape)
    inside = threading.Event()
    done = threading.Event()

    def work():
        inside.set()
        morphkit.warp(img, src, dst, method="tps", tolerance=0.001)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    inside.wait()
    counted = 0
    while not done.is_set():
        counted += 1
    t.join()
    # Thousands of iterations per millisecond when free; a held GIL allows a handful.
    assert counted > 10_000, counted


def test_morph_ends_are_the_images_and_frames_are_morphs():
    rng = np.random.default_rng(5)
    a = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
    b = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
    pa = [[20, 20], [60, 22], [40, 45]]
    pb = [[22, 18], [58, 25], [41, 42]]
    assert np.array_equal(morphkit.morph(a, b, pa, pa, 0.0), a)
    assert np.array_equal(morphkit.morph(a, b, pb, pb, 1.0), b)
    frames = morphkit.morph_frames(a, b, pa, pb, frames=3)
    assert len(frames) == 3
    got = list(frames)
    assert np.array_equal(got[1], morphkit.morph(a, b, pa, pb, 0.5))
    with pytest.raises(morphkit.InputError, match="outside"):
        morphkit.morph(a, b, pa, pb, 1.5)
    with pytest.raises(morphkit.InputError, match="different dtypes"):
        morphkit.morph(a, b.astype(np.uint16), pa, pb, 0.5)


def test_morph_and_average_equal_the_cli(cli, tmp_path, photo):
    other = morphkit.read_image(DATA / "astronaut.jpg")
    # The CLI's --size resizes; give both images at the same size so that it does not.
    a, b = photo[:512, :512], other[:512, :512]
    morphkit.write_image(tmp_path / "a.png", a)
    morphkit.write_image(tmp_path / "b.png", b)
    pa, pb = read_pts(DATA / "grace_hopper.pts"), read_pts(DATA / "astronaut.pts")
    write_txt(tmp_path / "pa.txt", pa)
    write_txt(tmp_path / "pb.txt", pb)
    cli("morph", "a.png", "b.png", "--points-a", "pa.txt", "--points-b", "pb.txt", "--t", "0.3", "-o", "m.png", cwd=tmp_path)
    assert np.array_equal(morphkit.morph(a, b, pa, pb, 0.3), morphkit.read_image(tmp_path / "m.png"))
    cli("average", "a.png", "b.png", "--points", "pa.txt", "pb.txt", "-o", "avg.png", cwd=tmp_path)
    avg, shape = morphkit.average([a, b], [pa, pb])
    assert np.array_equal(avg, morphkit.read_image(tmp_path / "avg.png"))
    assert np.allclose(shape, (pa + pb) / 2)


def test_videos_of_morph_frames_equal_the_clis(cli, tmp_path, photo):
    other = morphkit.read_image(DATA / "astronaut.jpg")
    a, b = photo[:256, :256], other[:256, :256]
    morphkit.write_image(tmp_path / "a.png", a)
    morphkit.write_image(tmp_path / "b.png", b)
    pa = np.array([[40.0, 40], [200, 50], [120, 200], [60, 150]])
    pb = pa + [[5, -3], [-4, 6], [3, 3], [-6, 2]]
    write_txt(tmp_path / "pa.txt", pa)
    write_txt(tmp_path / "pb.txt", pb)
    for ext in ["gif", "mp4", "webp"]:
        cli("morph", "a.png", "b.png", "--points-a", "pa.txt", "--points-b", "pb.txt", "--frames", 6, "--delay", 50, "-o", f"cli.{ext}", cwd=tmp_path)
        n = morphkit.write_video(tmp_path / f"py.{ext}", morphkit.morph_frames(a, b, pa, pb, frames=6), delay_ms=50)
        assert n == 6
        assert (tmp_path / f"py.{ext}").read_bytes() == (tmp_path / f"cli.{ext}").read_bytes(), ext
    # Any iterable; a generator of greys.
    assert morphkit.write_video(tmp_path / "g.gif", (np.full((20, 30), 20 * k, np.uint8) for k in range(4))) == 4
    assert morphkit.read_image(tmp_path / "g.gif").shape[:2] == (20, 30)
    for frames, message in [
        ([], "none given"),
        ([a, a[:100]], r"frames\[1\]"),
        ([a.astype(np.float32)], r"^frames\[0\]: image: float32"),
        (3, "an iterable of images"),
    ]:
        with pytest.raises(morphkit.InputError, match=message):
            morphkit.write_video(tmp_path / "bad.gif", frames)
    assert not (tmp_path / "bad.gif").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    with pytest.raises(morphkit.InputError, match="expected a .gif, .mp4 or .webp"):
        morphkit.write_video(tmp_path / "x.avi", [a])
    with pytest.raises(morphkit.InputError, match="cannot write"):
        morphkit.write_video(tmp_path / "no" / "such" / "x.gif", [a])
    with pytest.raises(morphkit.InputError, match="delay_ms 0"):
        morphkit.write_video(tmp_path / "x.gif", [a], delay_ms=0)


def test_image_files_round_trip(tmp_path):
    img = np.arange(4 * 5 * 3, dtype=np.uint16).reshape(4, 5, 3) * 1000
    morphkit.write_image(tmp_path / "x.png", img)
    back = morphkit.read_image(tmp_path / "x.png")
    assert back.dtype == np.uint16 and np.array_equal(back, img)
    with pytest.raises(morphkit.InputError, match="nope.png"):
        morphkit.read_image(tmp_path / "nope.png")
