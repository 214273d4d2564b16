"""Reference landmarks for morphkit::landmarks' tests, from the Python `mediapipe` package
(version 0.10.14, the same networks that morphkit embeds).

    pip install mediapipe==0.10.14 pillow
    python scripts/landmark_reference.py

Reads the portraits in crates/morphkit/tests/data/landmarks/ (astronaut.png from
scikit-image, grace_hopper.jpg from matplotlib), writes there
- two_faces.png: both heads side by side at a smaller scale (the several-faces test),
- reference.json: per image its size, MediaPipe FaceDetection's detections (short and full
  range: score, box [left, top, right, bottom] and the 6 keypoints, in pixels) and FaceMesh's
  468 landmarks of every face (static_image_mode=True, refine_landmarks=False), in pixels:
  x = normalised x · width, y = normalised y · height (pixel centres at integers);
  "grace_hopper.jpg:grey" is that photo made grey (BT.601 luma, see grey()) and given to
  MediaPipe as RGB with three equal channels.
"""
import json
import os

import mediapipe as mp
import numpy as np
from PIL import Image

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "crates", "morphkit",
                    "tests", "data", "landmarks")


def load_rgb(name):
    return np.asarray(Image.open(os.path.join(HERE, name)).convert("RGB"))


def make_two_faces():
    """The two heads (square crops about twice the face box) side by side, 240 px each."""
    crops = {"astronaut.png": (130, 35, 321, 226), "grace_hopper.jpg": (74, 50, 463, 439)}
    out = Image.new("RGB", (480, 240))
    for i, (name, box) in enumerate(crops.items()):
        tile = Image.open(os.path.join(HERE, name)).convert("RGB").crop(box)
        out.paste(tile.resize((240, 240), Image.LANCZOS), (240 * i, 0))
    out.save(os.path.join(HERE, "two_faces.png"))


def detections(rgb, model_selection):
    h, w = rgb.shape[:2]
    with mp.solutions.face_detection.FaceDetection(
            model_selection=model_selection, min_detection_confidence=0.5) as fd:
        res = fd.process(rgb)
    out = []
    for d in res.detections or []:
        bb = d.location_data.relative_bounding_box
        out.append({
            "score": float(d.score[0]),
            "box": [bb.xmin * w, bb.ymin * h, (bb.xmin + bb.width) * w, (bb.ymin + bb.height) * h],
            "keypoints": [[k.x * w, k.y * h] for k in d.location_data.relative_keypoints],
        })
    return out


def mesh(rgb, max_faces):
    h, w = rgb.shape[:2]
    with mp.solutions.face_mesh.FaceMesh(static_image_mode=True, max_num_faces=max_faces,
                                         refine_landmarks=False,
                                         min_detection_confidence=0.5) as fm:
        res = fm.process(rgb)
    return [[[p.x * w, p.y * h] for p in f.landmark] for f in res.multi_face_landmarks or []]


def grey(rgb):
    """ITU-R BT.601 luma, rounded: the same formula as the Rust tests' grey-scale copy."""
    r, g, b = (rgb[..., i].astype(np.int64) for i in range(3))
    y = ((299 * r + 587 * g + 114 * b + 500) // 1000).astype(np.uint8)
    return np.stack([y, y, y], axis=-1)


def main():
    make_two_faces()
    ref = {}
    for name in ["astronaut.png", "grace_hopper.jpg", "two_faces.png", "grace_hopper.jpg:grey"]:
        rgb = grey(load_rgb(name.split(":")[0])) if name.endswith(":grey") else load_rgb(name)
        ref[name] = {
            "width": rgb.shape[1],
            "height": rgb.shape[0],
            "short_range": detections(rgb, 0),
            "full_range": detections(rgb, 1),
            "mesh": mesh(rgb, 5),
        }
        print(name, {k: len(v) for k, v in ref[name].items() if isinstance(v, list)})
    with open(os.path.join(HERE, "reference.json"), "w") as f:
        json.dump(ref, f)
        f.write("\n")


if __name__ == "__main__":
    main()
