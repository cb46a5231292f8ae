#!/usr/bin/env python3
"""Cost against size (issue 15): writes the Cornell box of assets/cornell_spheres with its two
spheres re-tessellated as icospheres of a given subdivision level, so that the triangle count
grows about 4x per level while the image barely changes.

    python3 docs/size_sweep.py LEVEL OUT_DIR

writes OUT_DIR/scene.gltf and OUT_DIR/scene.bin (the box's own walls and light are copied;
each sphere keeps its centre, radius and material, with smooth normals). Plain Python, no
packages: level 8 (2.6 M triangles) takes about a minute. docs/size_sweep.sh runs the sweep.
"""
import json
import math
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ASSET = os.path.join(HERE, "..", "assets", "cornell_spheres")


def icosphere(level):
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
             (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [tuple(c / math.sqrt(x * x + y * y + z * z) for c in (x, y, z)) for x, y, z in verts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        cache = {}

        def mid(a, b):
            key = (a, b) if a < b else (b, a)
            i = cache.get(key)
            if i is None:
                (x1, y1, z1), (x2, y2, z2) = verts[a], verts[b]
                x, y, z = x1 + x2, y1 + y2, z1 + z2
                n = math.sqrt(x * x + y * y + z * z)
                verts.append((x / n, y / n, z / n))
                i = cache[key] = len(verts) - 1
            return i

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return verts, faces


def main():
    level, out = int(sys.argv[1]), sys.argv[2]
    os.makedirs(out, exist_ok=True)
    g = json.load(open(os.path.join(ASSET, "scene.gltf")))
    src = open(os.path.join(ASSET, g["buffers"][0]["uri"]), "rb").read()
    blob = bytearray()
    views, accessors = [], []

    def add(data, target, **accessor):
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        accessors.append(dict(accessor, bufferView=len(views) - 1))
        return len(accessors) - 1

    def copy(index):
        a = g["accessors"][index]
        v = g["bufferViews"][a["bufferView"]]
        data = src[v.get("byteOffset", 0):v.get("byteOffset", 0) + v["byteLength"]]
        rest = {k: a[k] for k in a if k != "bufferView"}
        return add(data, v.get("target", 34962), **rest)

    verts, faces = icosphere(level)
    for mesh in g["meshes"]:
        for prim in mesh["primitives"]:
            if "sphere" not in mesh["name"]:
                prim["attributes"] = {k: copy(i) for k, i in prim["attributes"].items()}
                prim["indices"] = copy(prim["indices"])
                continue
            box = g["accessors"][prim["attributes"]["POSITION"]]
            centre = [(lo + hi) / 2 for lo, hi in zip(box["min"], box["max"])]
            radius = (box["max"][0] - box["min"][0]) / 2
            pos = [tuple(c + radius * v for c, v in zip(centre, p)) for p in verts]
            lo = [min(p[k] for p in pos) for k in range(3)]
            hi = [max(p[k] for p in pos) for k in range(3)]
            position = add(struct.pack(f"<{3 * len(pos)}f", *[c for p in pos for c in p]), 34962,
                           componentType=5126, count=len(pos), type="VEC3", min=lo, max=hi)
            normal = add(struct.pack(f"<{3 * len(verts)}f", *[c for p in verts for c in p]), 34962,
                         componentType=5126, count=len(verts), type="VEC3")
            indices = add(struct.pack(f"<{3 * len(faces)}I", *[i for f in faces for i in f]), 34963,
                          componentType=5125, count=3 * len(faces), type="SCALAR")
            prim["attributes"] = {"POSITION": position, "NORMAL": normal}
            prim["indices"] = indices
    g["bufferViews"], g["accessors"] = views, accessors
    g["buffers"] = [{"uri": "scene.bin", "byteLength": len(blob)}]
    open(os.path.join(out, "scene.bin"), "wb").write(blob)
    json.dump(g, open(os.path.join(out, "scene.gltf"), "w"))
    print(f"level {level}: {2 * len(faces)} sphere triangles in {out}")


if __name__ == "__main__":
    main()
