#!/usr/bin/env bash
# The landmark fit (stage 1 of `morphkit face fit`) against eos (pip eos-py 1.5.0, Patrik
# Huber's 3DMM fitting library), on the same faces and the same landmarks: morphkit's model
# handed to eos as numpy arrays (PcaModel: mean, orthonormal basis, eigenvalues σ², triangles).
# 50 faces sampled from the model (α ~ N(0, 1)), random pose (yaw ±40°, pitch ±15°, roll ±5°),
# a scaled orthographic camera of a 512 × 512 image, MediaPipe's 468 landmark vertices
# projected with 1.5 px Gaussian noise. Per fitter: mean vertex error after similarity
# alignment to the true face (cm and % of the outer-eye-corner distance), landmark
# reprojection error (px), time per face (ms) and the ratio to morphkit's. morphkit's time is
# FIT.json's stages[0].seconds (the landmark stage alone, in the process); eos's is
# time.perf_counter() around the fitting call. See benchmarks/face_fit_eos.py for the rows,
# the regularisation of each (eos's λ and morphkit's W, σ in one unit) and what eos is given.
#
#   benchmarks/face_fit_eos.sh                                   # target/release/morphkit
#   MORPHKIT=/path/to/morphkit FACES=50 SEED=14 benchmarks/face_fit_eos.sh
#   SUBDIVISIONS=2 benchmarks/face_fit_eos.sh                    # a 7 257-vertex model instead
#
# Models: one built by morphkit itself (`face synth --count 80 --seed 1 --subdivisions 3`,
# 28 881 vertices as in benchmarks/face_fit.sh, then `face build`: 79 shape components) and
# examples/data/face_model.safetensors (468 vertices, 8 components). Python side in a local
# virtual environment (target/bench-venv-eos): eos-py==1.5.0 (a CPython 3.11 manylinux
# wheel), numpy==2.4.6, safetensors==0.8.0. Builds nothing:
# MORPHKIT (default target/release/morphkit, else `morphkit` on PATH) should be a release
# build for timings worth quoting.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -n "${MORPHKIT:-}" ]; then
  morphkit="$MORPHKIT"
  [ -x "$morphkit" ] || { echo "MORPHKIT=$morphkit is not an executable" >&2; exit 1; }
elif [ -x target/release/morphkit ]; then
  morphkit=target/release/morphkit
else
  morphkit="$(command -v morphkit || true)"
  [ -n "$morphkit" ] || { echo "no morphkit: set MORPHKIT or build target/release/morphkit" >&2; exit 1; }
fi
morphkit="$(cd "$(dirname "$morphkit")" && pwd)/$(basename "$morphkit")"
subdivisions="${SUBDIVISIONS:-3}"
out="$PWD/target/bench-face-eos"
venv="$PWD/target/bench-venv-eos"
mkdir -p "$out"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q eos-py==1.5.0 numpy==2.4.6 safetensors==0.8.0
fi
# The model is built anew by the morphkit under test (2 s; its faces change with `face synth`).
model="$out/synth_s${subdivisions}.safetensors"
rm -rf "$out/faces_s${subdivisions}"
"$morphkit" face synth --count 80 --seed 1 --subdivisions "$subdivisions" -o "$out/faces_s${subdivisions}" >/dev/null
"$morphkit" face build "$out/faces_s${subdivisions}" -o "$model" >/dev/null
rm -rf "$out/faces_s${subdivisions}"
echo "== $(date -u '+%Y-%m-%d %H:%M UTC') on $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "== morphkit: $morphkit ($("$morphkit" --version)); eos-py $("$venv/bin/python" -c 'import importlib.metadata as m; print(m.version("eos-py"))')"
"$venv/bin/python" benchmarks/face_fit_eos.py "$out" "$morphkit" "$model" examples/data/face_model.safetensors
echo "== load after: $(cut -d' ' -f1-3 /proc/loadavg)"
