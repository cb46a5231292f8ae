#!/bin/bash
# Measures BPT's connections per eye vertex (--connections: 0 = every light vertex, 1 = one
# drawn at random) at equal time on three scenes without a reference, by the relMSE between
# two renders of different seeds (twice the variance of one render):
#   - cornell_point_glass with its mirror and glass made diffuse (a point light, nothing
#     specular: the scene docs/light-paths-diffuse-point.sh makes);
#   - cornell_spheres with its mirror and glass made diffuse (an area light, nothing
#     specular);
#   - MetalRoughSpheresNoTextures from ../shared/gltf-samples under ../shared's lab.exr (an
#     environment light, rough metals and dielectrics).
# Pass scene names to measure some of them only: docs/connections.sh OUT SECONDS diffuse_area
# cornell_spheres and cornell_point_glass have references: `bidir converge ... --connections N`
# measures them (README, `--connections`).
# Usage: docs/connections.sh [OUT_DIR] [SECONDS] [SCENE...]   (about 7 minutes on 2 cores at 30 s;
# nothing else should run meanwhile)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/connections}
time=${2:-30}
mkdir -p "$out"
shift $(($# < 2 ? $# : 2))
scenes=${*:-diffuse_point diffuse_area metal_rough_lab}
cp assets/cornell_point_glass/cornell_point_glass.bin assets/cornell_spheres/cornell_spheres.bin "$out/"
python3 docs/diffuse_variant.py cornell_point_glass "$out/diffuse_point.gltf"
python3 docs/diffuse_variant.py cornell_spheres "$out/diffuse_area.gltf"
cargo build --release -q
bin=target/release/bidir
spheres=../shared/gltf-samples/MetalRoughSpheresNoTextures/glTF/MetalRoughSpheresNoTextures.gltf
lab=../shared/environments/lab.exr
render() { # name, connections, seed, scene args...
  local name=$1 n=$2 seed=$3
  shift 3
  $bin render "$@" --algo bpt --time "$time" --width 256 --height 256 --max-depth 8 \
    --connections "$n" --seed "$seed" -o "$out/${name}_c${n}_s${seed}.exr" \
    --stats "$out/${name}_c${n}_s${seed}.json" --quiet 2>> "$out/render.log"
}
for name in $scenes; do
  for seed in 1 2; do
    for n in 0 1; do
      if [ $name = metal_rough_lab ]; then
        render $name $n $seed "$spheres" --environment "$lab"
      else
        render $name $n $seed "$out/$name.gltf"
      fi
    done
  done
  for n in 0 1; do
    spp=$(sed -n 's/^ *"spp": \([0-9]*\).*/\1/p' "$out/${name}_c${n}_s1.json" | head -1)
    printf '%-16s --connections %s (%s spp): ' $name $n "$spp"
    $bin compare "$out/${name}_c${n}_s1.exr" "$out/${name}_c${n}_s2.exr" | grep -i relmse
  done
done
