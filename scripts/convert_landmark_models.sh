#!/usr/bin/env bash
# Converts MediaPipe's face detection and face mesh TFLite models (Apache-2.0, Google LLC,
# shipped in the `mediapipe==0.10.14` wheel on PyPI) to ONNX for morphkit::landmarks,
# checks the ONNX outputs against TensorFlow Lite's interpreter, and writes SHA256SUMS.
#
#   bash scripts/convert_landmark_models.sh
#
# Needs python3 with pip. The models are unpacked from the mediapipe 0.10.14 wheel
# (`pip download --no-deps`: mediapipe pins protobuf < 5, which tf2onnx's onnx cannot use, so it
# is not installed). Installs into a private venv (default /tmp/morphkit-convert-venv):
# tensorflow-cpu + tf2onnx 1.17 (conversion, TFLite interpreter) and onnxruntime (the check).
# Run once; the .onnx files are committed.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
out="$here/crates/morphkit/data/landmarks"
venv="${VENV:-/tmp/morphkit-convert-venv}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q tensorflow-cpu tf2onnx==1.17.0 onnxruntime
fi
py="$venv/bin/python"
wheel_dir="$(mktemp -d)"
trap 'rm -rf "$wheel_dir"' EXIT
"$venv/bin/pip" download -q --no-deps --only-binary=:all: mediapipe==0.10.14 -d "$wheel_dir"
(cd "$wheel_dir" && "$py" -m zipfile -e mediapipe-0.10.14-*.whl unpacked)
mp="$wheel_dir/unpacked/mediapipe"
mkdir -p "$out"
for rel in modules/face_detection/face_detection_short_range.tflite \
           modules/face_detection/face_detection_full_range_sparse.tflite \
           modules/face_landmark/face_landmark.tflite; do
  name="$(basename "$rel" .tflite)"
  case "$name" in
    # Sparse (DENSIFY) weights: tf2onnx 1.17 cannot read them; the wrapper densifies them first.
    *_sparse) "$py" "$here/scripts/tf2onnx_densify.py" "$mp/$rel" "$out/$name.onnx" ;;
    *) "$py" -m tf2onnx.convert --tflite "$mp/$rel" --output "$out/$name.onnx" --opset 13 ;;
  esac
  "$py" "$here/scripts/check_onnx_vs_tflite.py" "$mp/$rel" "$out/$name.onnx"
done
(cd "$out" && sha256sum *.onnx > SHA256SUMS)
cat "$out/SHA256SUMS"
