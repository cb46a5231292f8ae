#!/bin/bash
# Renders the rough-transmission picture of the README, and checks PT against BPT on it:
# assets/cornell_spheres with its glass sphere made rough (roughness 0.35, refracting) and its
# mirror sphere made a thin-walled dielectric that transmits 60% (roughness 0.25).
# Usage: docs/rough-transmission.sh [OUT_DIR]   (needs python3; about 8 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/rough-transmission}
mkdir -p "$out"
cp assets/cornell_spheres/cornell_spheres.bin "$out/"
python3 - "$out/scene.gltf" <<'PY'
import json, sys
d = json.load(open("assets/cornell_spheres/scene.gltf"))
for m in d["materials"]:
    if m["name"] == "glass":
        m["pbrMetallicRoughness"]["roughnessFactor"] = 0.35
    if m["name"] == "mirror":
        m["pbrMetallicRoughness"].update(
            {"metallicFactor": 0.0, "roughnessFactor": 0.25, "baseColorFactor": [0.9, 0.95, 1.0, 1.0]})
        m["extensions"] = {"KHR_materials_transmission": {"transmissionFactor": 0.6}}
d["extensionsUsed"] = sorted(set(d["extensionsUsed"]) | {"KHR_materials_transmission"})
json.dump(d, open(sys.argv[1], "w"))
PY
cargo build --release -q
bin=target/release/bidir
$bin render "$out/scene.gltf" --algo pt --width 256 --height 256 --spp 256 -o "$out/pt.exr"
$bin render "$out/scene.gltf" --algo bpt --width 256 --height 256 --spp 128 -o "$out/bpt.exr" -o "$out/bpt.png"
$bin compare "$out/bpt.exr" "$out/pt.exr"
