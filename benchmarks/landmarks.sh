#!/usr/bin/env bash
# Face landmarks: morphkit::landmarks (tract) against MediaPipe's own runtime (the Python
# `mediapipe` 0.10.14 package, XNNPACK; the same networks) and dlib (HOG face detector + the
# 68-point shape predictor), on the same photos: faces found, time per face (detection +
# landmarks, median), NME between them (mean point distance / outer-eye-corner distance) and
# time ratios (peer / morphkit).
#
#   benchmarks/landmarks.sh
#
# Photos: scikit-image's astronaut (512²), matplotlib's grace_hopper upscaled to 1 MP
# (974 × 1141, PIL bicubic), and the two-face test image. Python peers in a local virtual
# environment (target/bench-venv-landmarks): mediapipe==0.10.14, dlib-bin, pillow. dlib's
# model is Debian's libdlib-data (/usr/share/dlib/shape_predictor_68_face_landmarks.dat;
# installed here with apt-get when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
out="$PWD/target/bench-landmarks"
venv="$PWD/target/bench-venv-landmarks"
mkdir -p "$out"
predictor=/usr/share/dlib/shape_predictor_68_face_landmarks.dat
if [ ! -f "$predictor" ]; then
  apt-get update -qq && apt-get install -y -qq libdlib-data
fi
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q mediapipe==0.10.14 dlib-bin pillow
fi
py="$venv/bin/python"
echo "== $(date -u +%Y-%m-%d) on $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores"
"$py" benchmarks/landmarks_peers.py "$out" "$predictor" 2> >(grep -v -E '^(W0000|I0000|WARNING: All log)' >&2)
LANDMARK_PEERS="$out/peers.json" cargo bench -q -p morphkit-benchmarks --bench landmarks -- "${@}"
