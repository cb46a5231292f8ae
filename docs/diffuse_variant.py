"""Writes a copy of an assets/ scene with its mirror and glass made diffuse (Lambert, grey 0.7),
so that every path is one eye subpaths can sample too. Used by docs/light-paths-diffuse-point.sh
and docs/connections.sh. Usage: python3 docs/diffuse_variant.py SCENE OUT.gltf (SCENE names a
folder of assets/; the scene's .bin must be copied beside OUT.gltf)."""
import json
import sys

scene, out = sys.argv[1], sys.argv[2]
d = json.load(open(f"assets/{scene}/scene.gltf"))
for i, m in enumerate(d["materials"]):
    if m["name"] in ("mirror", "glass"):
        d["materials"][i] = {
            "name": m["name"] + "_made_diffuse",
            "pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.7, 0.7, 1.0],
                                     "metallicFactor": 0.0, "roughnessFactor": 1.0},
            "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}},
        }
json.dump(d, open(out, "w"))
