#!/bin/bash
# Measures BPT's light subpath default on a scene lit by a delta light with nothing specular:
# assets/cornell_point_glass with its mirror and glass spheres made Lambert (grey 0.7), so
# every path is one eye subpaths can sample too. One light subpath per pixel against one per
# four, at equal time, by the relMSE between two renders of different seeds (no reference
# needed; it is twice the variance of one render). Two interleaved rounds.
# Usage: docs/light-paths-diffuse-point.sh [OUT_DIR] [SECONDS]   (about 5 minutes on 2 cores
# at 30 s; nothing else should run meanwhile)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/light-paths-diffuse-point}
time=${2:-30}
mkdir -p "$out"
cp assets/cornell_point_glass/cornell_point_glass.bin "$out/"
python3 docs/diffuse_variant.py cornell_point_glass "$out/scene.gltf"
cargo build --release -q
bin=target/release/bidir
pixels=$((256 * 256))
for round in 1 2; do
  for seed in 1 2; do
    for n in $pixels $((pixels / 4)); do
      $bin render "$out/scene.gltf" --algo bpt --time "$time" --width 256 --height 256 \
        --max-depth 8 --light-paths $n --seed $((10 * round + seed)) -o "$out/n${n}_r${round}_s${seed}.exr" --quiet 2>> "$out/render.log"
    done
  done
  for n in $pixels $((pixels / 4)); do
    printf 'round %s, %6s light subpaths: ' $round $n
    $bin compare "$out/n${n}_r${round}_s1.exr" "$out/n${n}_r${round}_s2.exr" | grep -i relmse
  done
done
