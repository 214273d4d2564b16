#!/usr/bin/env bash
# Fitting the face model to photos against ground truth (see benchmarks/benches/face_fit.rs):
# 50 faces sampled from a model of synthetic faces, random pose and light, rendered over a real
# photo, landmarks with 1.5 px noise; vertex, landmark and rotation errors, PSNR over the face,
# and the time of each stage.
#
#   benchmarks/face_fit.sh
#
# Then the same for two public-domain portraits (real photos) with MediaPipe's landmarks.
# eos (pip eos-py) on the same faces and landmarks, beside morphkit's landmark stage:
# benchmarks/face_fit_eos.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== $(date -u +%Y-%m-%d) on $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
cargo bench -q -p morphkit-benchmarks --bench face_fit -- "${@}"
