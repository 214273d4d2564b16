#!/bin/sh
# Regenerates the files of examples/data/ (see README.md there) with morphkit itself, from
# the library's public-domain test photos and its built-in synthetic faces.
#
#   cargo build -p morphkit-cli && MORPHKIT=target/debug/morphkit sh examples/data/make.sh
#
# Run from the repository root. Everything is deterministic: running it again gives the
# same files (JPEG encoding included), except for rounding of the landmark coordinates,
# which are found by the landmark networks and written with two decimals.
set -eu
M=${MORPHKIT:-morphkit}
case $M in */*) M=$(cd "$(dirname "$M")" && pwd)/$(basename "$M") ;; esac
D=examples/data
PHOTOS=crates/morphkit/tests/data/landmarks
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

# Two decimals are plenty for pixel coordinates and keep the files readable.
round() { awk 'NR <= 3 || /}/ { print; next } { printf "%.2f %.2f\n", $1, $2 }' "$1"; }

# Photos: Grace Hopper as it is; the astronaut portrait and the two-face image as JPEG
# (an identity warp re-encodes them).
cp "$PHOTOS/grace_hopper.jpg" "$D/grace_hopper.jpg"
printf '10 10\n100 10\n10 100\n' >"$T/id.csv"
"$M" warp "$PHOTOS/astronaut.png" --from "$T/id.csv" --to "$T/id.csv" -o "$D/astronaut.jpg"
"$M" warp "$PHOTOS/two_faces.png" --from "$T/id.csv" --to "$T/id.csv" -o "$D/two_faces.jpg"

# Landmarks: dlib's 68 points of both portraits, MediaPipe's 468 of Grace Hopper.
"$M" landmarks "$D/grace_hopper.jpg" --scheme ibug68 -o "$T/gh68.pts"
round "$T/gh68.pts" >"$D/grace_hopper.pts"
"$M" landmarks "$D/astronaut.jpg" --scheme ibug68 -o "$T/as68.pts"
round "$T/as68.pts" >"$D/astronaut.pts"
"$M" landmarks "$D/grace_hopper.jpg" -o "$T/gh468.pts"
round "$T/gh468.pts" >"$D/grace_hopper_468.pts"

# A smile: the mouth corners (points 48 and 54) 10 px up and 4 px out, the lips 3 px up.
awk 'NR <= 3 || /}/ { print; next }
     { x = $1; y = $2; i = NR - 4
       if (i == 48) { x -= 4; y -= 10 }
       if (i == 54) { x += 4; y -= 10 }
       if ((i >= 49 && i <= 53) || (i >= 60 && i <= 64)) y -= 3
       printf "%.2f %.2f\n", x, y }' "$D/grace_hopper.pts" >"$D/grace_hopper_smile.pts"

# 40 pseudo-random points in 400 x 300 (Park & Miller's generator, exact in awk's doubles).
awk 'BEGIN { s = 2026; print "x,y"
             for (i = 0; i < 40; i++) {
               s = (s * 16807) % 2147483647; x = s / 2147483647 * 400
               s = (s * 16807) % 2147483647; y = s / 2147483647 * 300
               printf "%.1f,%.1f\n", x, y } }' >"$D/points.csv"

# A polygon cage around her head (6 vertices in order, x y a line) and the cage with its
# right side pulled out and up.
printf '150 60\n370 60\n410 250\n350 430\n170 430\n110 250\n' >"$D/grace_hopper_cage.txt"
printf '150 60\n400 40\n450 230\n350 430\n170 430\n110 250\n' >"$D/grace_hopper_cage_bent.txt"

# A 2D Bernstein lattice at rest over Grace Hopper's photo.
"$M" ffd init "$D/grace_hopper.jpg" --degree 3,3 -o "$D/grace_hopper_lattice.json"

# A synthetic face (468 vertices, registered with the model below) and the model: 40
# synthetic faces, 8 shape and 8 colour components; the smile direction learnt from them.
# The model records its training files' names: build it inside the scratch folder.
R=$(pwd)
(cd "$T" && "$M" face synth --count 40 --seed 1 --subdivisions 0 -o faces/ &&
    "$M" face build faces/ --components 8 -o "$R/$D/face_model.safetensors" &&
    "$M" face attribute "$R/$D/face_model.safetensors" --faces faces/ \
        --labels faces/labels.csv --column smile -o "$R/$D/smile.json")
"$M" face synth --count 1 --seed 7 --subdivisions 0 -o "$T/one/"
cp "$T/one/face_0000.ply" "$D/face.ply"

# A closed mesh: an icosphere (1280 triangles) pulled into a peanut by direct manipulation
# of a lattice, as OBJ; its box cage (26 vertices); the cage bent (its right end lifted).
"$M" mesh primitive icosphere --subdivisions 3 -o "$T/sphere.obj"
"$M" ffd init "$T/sphere.obj" --degree 4,2,2 -o "$T/sphere_lattice.json"
"$M" ffd drag "$T/sphere_lattice.json" --from 1,0,0 --to 1.6,0,0 --from -1,0,0 --to -1.6,0,0 \
    --from 0,1,0 --to 0,0.45,0 --from 0,-1,0 --to 0,-0.45,0 \
    --from 0,0,1 --to 0,0,0.45 --from 0,0,-1 --to 0,0,-0.45 \
    --from 0.7,0.7,0 --to 1,0.75,0 --from -0.7,0.7,0 --to -1,0.75,0 \
    --from 0.7,-0.7,0 --to 1,-0.75,0 --from -0.7,-0.7,0 --to -1,-0.75,0 -o "$T/peanut.json"
"$M" ffd apply "$T/sphere.obj" --lattice "$T/peanut.json" -o "$D/peanut.obj"
"$M" cage make "$D/peanut.obj" --box 2 -o "$D/peanut_cage.obj"
"$M" ffd init "$D/peanut_cage.obj" --degree 2,2,2 -o "$T/cage_lattice.json"
"$M" ffd drag "$T/cage_lattice.json" --from 1.8,0,0 --to 1.5,0,0.9 -o "$T/bend.json"
"$M" ffd apply "$D/peanut_cage.obj" --lattice "$T/bend.json" -o "$D/peanut_cage_bent.obj"

# A tiny file in the Basel Face Model layout (5 vertices), the import test's fixture.
cp crates/morphkit/tests/data/bfm_fixture.h5 "$D/bfm_fixture.h5"
