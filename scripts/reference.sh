#!/usr/bin/env bash
# The main job on the shipped reference data, from meshes to the test-rig torque table:
#   1. rotary-valve flow areas from the reference spool and sleeve meshes (areas/rotary_valve.*)
#   2. chamber volumes and commutation areas of both orbit motors (areas/orbit_60.*, orbit_185.*)
#   3. the paper's Table 1 test-rig matrix on the baseline model (out/rig/)
#   4. the paper's Fig. 12 manoeuvre (75° sine, 0.2 Hz, 30 km/h) on the tractor (out/sine/)
# Usage: bash scripts/reference.sh [OUT_DIR]   (default: out/)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out}
cargo build --release -p flowareas -p steer
bin=${CARGO_TARGET_DIR:-target}/release   # where cargo build put them
"$bin/flowareas" mesh meshes/spool.stl meshes/sleeve.stl --out areas/
"$bin/flowareas" plot areas/rotary_valve.csv --out areas/
for size in 60 185; do
  "$bin/flowareas" gerotor meshes/gerotor_orbit_${size}_rotor.stl meshes/gerotor_orbit_${size}_stator.stl --out areas/
  "$bin/flowareas" plot areas/orbit_${size}.csv --out areas/
done
"$bin/steer" rig sim/rig/table1.toml --out "$out/rig"
# the loop is also drawn normalised by the baseline's peak, as in the paper
"$bin/steer" run sim/manoeuvres/sine_75deg_0p2hz.toml --out "$out/sine" --baseline-peak "1.372 N·m"
echo "tables in areas/, rig results in $out/rig/, the road manoeuvre in $out/sine/"
