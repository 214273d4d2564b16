"""The peers of benchmarks/landmarks.sh: MediaPipe (Python) and dlib on the benchmark photos.

    python landmarks_peers.py OUT_DIR SHAPE_PREDICTOR.dat

Writes OUT_DIR/<photo>.png (the photos, as morphkit reads them) and OUT_DIR/peers.json:
per photo its size and, per peer, faces found, median time per face (ms, detection +
landmarks, over 20 runs after a warm-up; models loaded once) and the largest face's points
(MediaPipe: 468, dlib: 68), in pixels.
"""
import json
import os
import statistics
import sys
import time

import dlib
import mediapipe as mp
import numpy as np
from PIL import Image

out, predictor_path = sys.argv[1], sys.argv[2]
data = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates", "morphkit",
                    "tests", "data", "landmarks")
RUNS = 20

photos = {
    "astronaut_512": Image.open(os.path.join(data, "astronaut.png")).convert("RGB"),
    "grace_hopper_1mp": Image.open(os.path.join(data, "grace_hopper.jpg")).convert("RGB")
    .resize((974, 1141), Image.BICUBIC),
    "two_faces": Image.open(os.path.join(data, "two_faces.png")).convert("RGB"),
}


def median_ms(f):
    f()
    times = []
    for _ in range(RUNS):
        t = time.perf_counter()
        r = f()
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1e3, r


def area(p):
    p = np.asarray(p)
    return np.ptp(p[:, 0]) * np.ptp(p[:, 1])


mesh = mp.solutions.face_mesh.FaceMesh(static_image_mode=True, max_num_faces=5,
                                       refine_landmarks=False, min_detection_confidence=0.5)
detector = dlib.get_frontal_face_detector()
predictor = dlib.shape_predictor(predictor_path)
result = {}
for name, im in photos.items():
    im.save(os.path.join(out, name + ".png"))
    rgb = np.asarray(im)
    h, w = rgb.shape[:2]

    def run_mp():
        r = mesh.process(rgb)
        return [[[p.x * w, p.y * h] for p in f.landmark] for f in r.multi_face_landmarks or []]

    def run_dlib():
        # Upsample once: dlib's HOG detector misses faces under 80 px otherwise.
        rects = detector(rgb, 1)
        return [[[p.x, p.y] for p in predictor(rgb, r).parts()] for r in rects]

    entry = {"width": w, "height": h}
    for peer, f in [("mediapipe", run_mp), ("dlib", run_dlib)]:
        ms, faces = median_ms(f)
        faces.sort(key=area, reverse=True)
        entry[peer] = {
            "faces": len(faces),
            "ms": ms,
            "ms_per_face": ms / max(1, len(faces)),
            "points": faces[0] if faces else [],
        }
        print(f"{name}: {peer} {len(faces)} face(s), {ms:.2f} ms ({ms / max(1, len(faces)):.2f} ms/face)")
    result[name] = entry
with open(os.path.join(out, "peers.json"), "w") as f:
    json.dump(result, f)
