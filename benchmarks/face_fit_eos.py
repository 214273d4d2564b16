"""The landmark fit of benchmarks/face_fit_eos.sh: morphkit's against eos's, same faces, same landmarks.

    python face_fit_eos.py OUT_DIR MORPHKIT MODEL.safetensors [MODEL.safetensors ...]

For each model (a morphkit model file, read here with the `safetensors` package):
  * FACES faces (default 50, seed SEED, default 14): α ~ N(0, 1) per shape component, the
    face S = S̄ + Σ αᵢσᵢsᵢ (cm), a random pose (yaw ±40°, pitch ±15°, roll ±5°, uniform), a
    scaled orthographic camera of a 512 × 512 image (12–18 px/cm, the face's centre within
    ±20 px of the image centre), the 468 landmark vertices (MediaPipe's ids, vertex i =
    landmark i) projected, plus Gaussian noise of 1.5 px per coordinate;
  * morphkit: `MORPHKIT face fit MODEL GREY.png --landmarks L.pts --landmark-map mediapipe468
    --stage landmarks -o FIT.json`, one process per face; its time is FIT.json's
    stages[0].seconds (the landmark stage alone: no process start, no file reading, no light
    fit), the wall time of the process is reported beside it;
  * eos (pip eos-py): the same arrays handed to eos.morphablemodel.PcaModel (mean, the
    orthonormal basis as columns, eigenvalues σᵢ², the triangles) and MorphableModel, the
    landmarks as eos.core.Landmark named "0" … "467" and a LandmarkMapper file mapping name i to
    vertex i; timed with time.perf_counter() around the fitting call only. eos's
    fit_shape_and_pose needs an expression model (it calls .value() on it without checking):
    it gets a one-component expression PcaModel that is zero everywhere (its coefficient
    solves to 0 and changes nothing); no landmark definitions in the MorphableModel.

Rows, per model (the fitters run face by face in turn, after one warm-up fit each, so that a
change of the machine's load falls on all of them):
  * mean face: α = 0, what knowing nothing about the shape gives;
  * morphkit with its defaults (--prior 1, --landmark-noise 1 % of the landmarks'
    bounding-box diagonal, 10 rounds: half alternation, half joint Levenberg–Marquardt over
    camera and shape), and with --landmark-noise 1.5 (the true noise, so W = 1 is the
    Bayesian weight);
  * eos.fitting.fit_shape_and_pose, the overload with fixed landmark-to-vertex
    correspondences (no contour: MediaPipe's 468 points are all fixed vertices), all shape
    components: λ = 30 and 5 iterations (the binding's defaults), λ = 0.75 (the same prior
    weight as morphkit's second row) with 5 and with 50 iterations;
  * the same with the contour overload: an EdgeTopology built here from the triangles
    (1-based, first face 0 on a boundary edge), ContourLandmarks with empty right/left lists
    and an empty ModelContour (so only the occluding-edge search runs, with no landmarks);
  * eos's linear pieces: estimate_orthographic_projection_linear on the mean face's landmark
    vertices, then one fit_shape_to_landmarks_linear (λ = 0.75).

The regularisation, in one unit: every fitter here minimises ‖reprojection residual‖²/σ² +
W·‖α‖² with α in standard deviations (W = 1: the Bayesian weight for landmark noise σ). eos
writes it as ‖r‖²/σ₂D² + λ‖α‖² with σ₂D = √3 px fixed (fit_shape_to_landmarks_linear's
default), so λ = W·σ²/σ₂D² = W·σ²/3: the Bayesian weight for the true 1.5 px noise is
λ = 2.25/3 = 0.75. morphkit's W is --prior (default 1) and σ is --landmark-noise (default
1 % of the landmarks' bounding-box diagonal, here about 3.5 px: equivalent λ ≈ 4). eos's own
default is λ = 30 (the Python binding's default of fit_shape_and_pose).

Error: the fitted shape (from the returned coefficients: S̄ + Σ αᵢσᵢsᵢ over all vertices) is
aligned to the true shape by a similarity (Procrustes: rotation, translation, scale), then the
mean vertex distance (cm, and % of the true outer-eye-corner distance, vertices 33–263);
landmark error: the mean distance (px) between the given (noisy) landmarks and the fitted
shape's landmark vertices under the fitted camera.

Writes OUT_DIR/<model>/ (inputs, fits) and OUT_DIR/results.json, prints a markdown table.
"""
import json
import os
import statistics
import struct
import subprocess
import sys
import time
import zlib

import eos
import numpy as np
from safetensors.numpy import load_file

FACES = int(os.environ.get("FACES", "50"))
SEED = int(os.environ.get("SEED", "14"))
SIZE = 512
NOISE_PX = 1.5
SIGMA_2D_SQ = 3.0  # eos's detector variance: σ₂D = √3 px unless given
LAMBDA_BAYES = NOISE_PX**2 / SIGMA_2D_SQ  # W = 1 at σ = 1.5 px, in eos's λ
EYES = (33, 263)


def grey_png(path, w, h):
    raw = b"".join(b"\x00" + b"\x80" * w for _ in range(h))

    def chunk(kind, data):
        c = kind + data
        return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c) & 0xFFFFFFFF)

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))
    with open(path, "wb") as f:
        f.write(png)


def write_pts(path, pts):
    with open(path, "w") as f:
        f.write(f"version: 1\nn_points: {len(pts)}\n{{\n")
        for x, y in pts:
            f.write(f"{x:.4f} {y:.4f}\n")
        f.write("}\n")


def rotation(yaw, pitch, roll):
    """Degrees; yaw about y, pitch about x, roll about z (model: x right, y up, z out of the face)."""
    y, p, r = np.radians([yaw, pitch, roll])
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rx = np.array([[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    rz = np.array([[np.cos(r), -np.sin(r), 0], [np.sin(r), np.cos(r), 0], [0, 0, 1]])
    return rz @ rx @ ry


def procrustes_error(fit, truth):
    """Mean vertex distance after the similarity transform that best maps fit onto truth."""
    a = fit - fit.mean(0)
    b = truth - truth.mean(0)
    u, s, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(u @ vt))
    D = np.diag([1, 1, d])
    r = u @ D @ vt
    scale = (s * np.diag(D)).sum() / (a**2).sum()
    return np.linalg.norm(scale * a @ r - b, axis=1).mean()


def project(P, X):
    h = np.hstack([X, np.ones((len(X), 1))]) @ np.asarray(P, dtype=np.float64).T
    return h[:, :2] / h[:, 2:3]


def edge_topology(triangles):
    """eos's EdgeTopology (1-based ids; first face 0 for a boundary edge)."""
    faces = {}
    for f, tri in enumerate(triangles):
        for k in range(3):
            a, b = int(tri[k]), int(tri[(k + 1) % 3])
            faces.setdefault((min(a, b), max(a, b)), []).append(f + 1)
    adj_f, adj_v = [], []
    for (a, b), fs in faces.items():
        adj_f.append([0, fs[0]] if len(fs) == 1 else [fs[0], fs[1]])
        adj_v.append([a + 1, b + 1])
    return eos.morphablemodel.EdgeTopology(adj_f, adj_v)


def run_model(model_path, morphkit, out):
    name = os.path.splitext(os.path.basename(model_path))[0]
    d = os.path.join(out, name)
    os.makedirs(d, exist_ok=True)
    t = load_file(model_path)
    mean = t["shape_mean"].astype(np.float64)
    basis = t["shape_basis"].astype(np.float64)  # [k, 3n], orthonormal rows
    sigma = t["shape_sigma"].astype(np.float64)
    tri = t["triangles"].astype(np.int64)
    lmk = t["landmarks"].astype(np.int64)
    assert len(lmk) == 468 and (lmk == np.arange(468)).all(), "expects MediaPipe's 468 landmarks"
    k, n = len(sigma), mean.size // 3

    def shape_of(alpha):
        a = np.zeros(k)
        a[: len(alpha)] = alpha
        return (mean + (a * sigma) @ basis).reshape(n, 3)

    # The faces, landmarks and cameras.
    rng = np.random.default_rng(SEED)
    grey = os.path.join(d, "grey.png")
    grey_png(grey, SIZE, SIZE)
    faces = []
    for i in range(FACES):
        alpha = rng.standard_normal(k)
        S = shape_of(alpha)
        yaw, pitch, roll = rng.uniform(-40, 40), rng.uniform(-15, 15), rng.uniform(-5, 5)
        R = rotation(yaw, pitch, roll)
        s = rng.uniform(12, 18)
        c = SIZE / 2 - 0.5 + rng.uniform(-20, 20, 2)
        X = (S[lmk] - S[lmk].mean(0)) @ R.T
        pts = np.stack([c[0] + s * X[:, 0], c[1] - s * X[:, 1]], 1)  # image y down
        pts += rng.normal(0, NOISE_PX, pts.shape)
        pts_path = os.path.join(d, f"face_{i:03d}.pts")
        write_pts(pts_path, pts)
        faces.append({"alpha": alpha, "S": S, "pts": pts, "pts_path": pts_path,
                      "eyes": np.linalg.norm(S[EYES[0]] - S[EYES[1]]),
                      "bbox_diag": float(np.linalg.norm(np.ptp(pts, 0)))})

    rows = []

    def record(label, settings, lam, fits):
        """fits: per face (alpha, P 3×4, seconds, wall seconds or None)."""
        errs, pct, lm, ms, wall = [], [], [], [], []
        for f, (alpha, P, sec, w) in zip(faces, fits):
            S = shape_of(alpha)
            e = procrustes_error(S, f["S"])
            errs.append(e)
            pct.append(100 * e / f["eyes"])
            if P is not None:
                lm.append(np.linalg.norm(project(P, S[lmk]) - f["pts"], axis=1).mean())
            ms.append(1e3 * sec)
            if w is not None:
                wall.append(1e3 * w)
        rows.append({
            "model": name, "vertices": n, "components": k, "fitter": label, "settings": settings,
            "lambda": lam, "vertex_error_cm": float(np.mean(errs)),
            "vertex_error_pct_eyes": float(np.mean(pct)),
            "landmark_error_px": float(np.mean(lm)) if lm else None,
            "ms_mean": float(np.mean(ms)) if ms[0] > 0 else None,
            "ms_median": float(statistics.median(ms)) if ms[0] > 0 else None,
            "wall_ms_median": float(statistics.median(wall)) if wall else None,
        })
        r = rows[-1]
        print(f"  {name} {label} [{settings}]: {r['vertex_error_cm']:.4f} cm, "
              f"{r['ms_median'] or 0:.2f} ms median", file=sys.stderr)

    # eos: the model as numpy arrays.
    tri_list = tri.tolist()
    f32 = lambda a: np.ascontiguousarray(a, dtype=np.float32)
    shape_model = eos.morphablemodel.PcaModel(f32(mean), f32(basis.T), f32(sigma**2), tri_list)
    color_model = eos.morphablemodel.PcaModel(
        f32(t["color_mean"]), f32(t["color_basis"].T), f32(t["color_sigma"] ** 2), tri_list)
    # fit_shape_and_pose needs an expression model (it calls .value() on it): one component
    # that is zero everywhere, so its coefficient is 0 and it changes nothing.
    expr_model = eos.morphablemodel.PcaModel(
        f32(np.zeros(3 * n)), f32(np.zeros((3 * n, 1))), f32(np.ones(1)), tri_list)
    mm = eos.morphablemodel.MorphableModel(shape_model, expr_model, color_model)
    mapping = os.path.join(d, "mediapipe468_to_model.toml")
    with open(mapping, "w") as fh:
        fh.write("# MediaPipe landmark i is model vertex i.\n[landmark_mappings]\n")
        fh.writelines(f'"{i}" = {i}\n' for i in range(468))
    mapper = eos.core.LandmarkMapper(mapping)
    # For the contour overload: no contour landmarks (MediaPipe's 468 points are all fixed
    # vertices), an empty model contour, and the edge topology of the triangles.
    contour_toml = os.path.join(d, "no_contour_landmarks.toml")
    with open(contour_toml, "w") as fh:
        fh.write("[contour_landmarks]\nright = []\nleft = []\n")
    model_contour_json = os.path.join(d, "no_model_contour.json")
    with open(model_contour_json, "w") as fh:
        json.dump({"model_contour": {"right_contour": [], "left_contour": []}}, fh)
    contour_landmarks = eos.fitting.ContourLandmarks.load(contour_toml)
    model_contour = eos.fitting.ModelContour.load(model_contour_json)
    edges = edge_topology(tri)

    def morphkit_fit(noise):
        def run(i, f):
            fit_path = os.path.join(d, f"fit_{i:03d}_{'noise' if noise else 'default'}.json")
            cmd = [morphkit, "face", "fit", model_path, grey, "--landmarks", f["pts_path"],
                   "--landmark-map", "mediapipe468", "--stage", "landmarks", "--force",
                   "-o", fit_path]
            if noise:
                cmd += ["--landmark-noise", str(NOISE_PX)]
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            w = time.perf_counter() - t0
            with open(fit_path) as fh:
                j = json.load(fh)
            return np.array(j["shape"]), j["cameras"][0]["P"], j["stages"][0]["seconds"], w
        return run

    def eos_full(lam, iterations=5, contour=False):
        def run(i, f):
            lms = [eos.core.Landmark(str(j), f32(p)) for j, p in enumerate(f["pts"])]
            if contour:
                t0 = time.perf_counter()
                mesh, rp, alpha, _ = eos.fitting.fit_shape_and_pose(
                    mm, lms, mapper, SIZE, SIZE, edges, contour_landmarks, model_contour,
                    num_iterations=iterations, lambda_identity=lam)
                sec = time.perf_counter() - t0
            else:
                t0 = time.perf_counter()
                mesh, rp, alpha, _ = eos.fitting.fit_shape_and_pose(
                    mm, lms, mapper, SIZE, SIZE, num_iterations=iterations, lambda_identity=lam)
                sec = time.perf_counter() - t0
            P = eos.fitting.get_3x4_affine_camera_matrix(rp, SIZE, SIZE).astype(np.float64)
            return np.array(alpha), P, sec, None
        return run

    ids = list(range(468))
    mean_pts = [f32([*mean[3 * i: 3 * i + 3], 1.0]) for i in ids]

    def eos_linear(lam):
        """One camera from the mean face's landmark vertices, then one shape solve."""
        def run(i, f):
            img = [f32(p) for p in f["pts"]]
            t0 = time.perf_counter()
            pose = eos.fitting.estimate_orthographic_projection_linear(img, mean_pts, True, SIZE)
            rp = eos.fitting.RenderingParameters(pose, SIZE, SIZE)
            P = eos.fitting.get_3x4_affine_camera_matrix(rp, SIZE, SIZE)
            alpha = eos.fitting.fit_shape_to_landmarks_linear(shape_model, P, img, ids, **{"lambda": lam})
            sec = time.perf_counter() - t0
            return np.array(alpha), P.astype(np.float64), sec, None
        return run

    lb = f"{LAMBDA_BAYES:.2f}"
    # The equivalent eos λ of morphkit's default σ, averaged over the faces.
    lam_default = float(np.mean([(0.01 * f["bbox_diag"]) ** 2 / SIGMA_2D_SQ for f in faces]))
    fitters = [
        ("mean face (α = 0)", "no fit", None, lambda i, f: (np.zeros(k), None, 0.0, None)),
        ("morphkit", "defaults: W = 1, σ = 1 % of bbox diagonal, 10 rounds", lam_default,
         morphkit_fit(False)),
        ("morphkit", "W = 1, --landmark-noise 1.5, 10 rounds", LAMBDA_BAYES, morphkit_fit(True)),
        ("eos fit_shape_and_pose", "λ = 30 (its default), 5 iterations", 30.0, eos_full(30.0)),
        ("eos fit_shape_and_pose", f"λ = {lb} (W = 1 at 1.5 px), 5 iterations", LAMBDA_BAYES,
         eos_full(LAMBDA_BAYES)),
        ("eos fit_shape_and_pose", f"λ = {lb}, 50 iterations", LAMBDA_BAYES,
         eos_full(LAMBDA_BAYES, iterations=50)),
        ("eos fit_shape_and_pose", f"λ = {lb}, 5 iterations, contour overload (edge topology, "
         "empty contours)", LAMBDA_BAYES, eos_full(LAMBDA_BAYES, contour=True)),
        ("eos linear pieces", f"λ = {lb}: camera on the mean face, one shape solve", LAMBDA_BAYES,
         eos_linear(LAMBDA_BAYES)),
    ]
    # Warm-up (the first calls pay for page faults of the model's arrays and the binary).
    for _, _, _, run in fitters:
        run(0, faces[0])
    # Face by face, every fitter in turn, so that a change of the machine's load falls on all.
    fits = [[] for _ in fitters]
    for i, f in enumerate(faces):
        for j, (_, _, _, run) in enumerate(fitters):
            fits[j].append(run(i, f))
    for (label, settings, lam, _), fs in zip(fitters, fits):
        record(label, settings, lam, fs)
    return rows



def main():
    out, morphkit, models = sys.argv[1], sys.argv[2], sys.argv[3:]
    rows = []
    for m in models:
        rows += run_model(m, morphkit, out)
    with open(os.path.join(out, "results.json"), "w") as fh:
        json.dump(rows, fh, indent=1)
    print()
    for model in dict.fromkeys(r["model"] for r in rows):
        rs = [r for r in rows if r["model"] == model]
        mk = [r for r in rs if r["fitter"] == "morphkit"]
        print(f"### {model}: {rs[0]['vertices']} vertices, {rs[0]['components']} shape components, "
              f"{FACES} faces, 468 landmarks, 1.5 px noise, 512 × 512")
        print()
        print("| fitter | settings | eos-equivalent λ | vertex error (cm) | % of eye-corner distance "
              "| landmark error (px) | mean ms / face | median ms / face | × morphkit (W = 1, σ = 1.5 px) "
              "| median wall ms / process |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        ref = mk[-1]["ms_median"] if mk else None
        for r in rs:
            f = lambda v, p: "–" if v is None else f"{v:.{p}f}"
            ratio = f"{r['ms_median'] / ref:.2f}" if r["ms_median"] and ref else "–"
            print(f"| {r['fitter']} | {r['settings']} | {f(r['lambda'], 2)} | {r['vertex_error_cm']:.4f} "
                  f"| {r['vertex_error_pct_eyes']:.2f} | {f(r['landmark_error_px'], 2)} "
                  f"| {f(r['ms_mean'], 2)} | {f(r['ms_median'], 2)} | {ratio} | {f(r['wall_ms_median'], 0)} |")
        print()


if __name__ == "__main__":
    main()
