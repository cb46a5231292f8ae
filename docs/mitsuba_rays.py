#!/usr/bin/env python3
"""Replays the rays of `bidir bench-rays --save-rays FILE` in Mitsuba 3, on the same mesh.

Issue 14 compares bidir's ray queries with Mitsuba 3's on the same machine. This script
times Mitsuba's `scene.ray_intersect_preliminary` (closest hit) and `scene.ray_test` (any
hit) on exactly the rays bidir timed, so the two can run side by side, taking turns
(docs/bench_against_mitsuba.sh), instead of against a figure from another day. The mesh is
the glTF scene's triangles (every mesh primitive of the default scene, node transforms
applied), handed to Mitsuba as one mesh; materials do not matter to ray queries.

Needs Mitsuba 3 and numpy (`pip install mitsuba==3.9.1 numpy` in a virtual environment) and,
for the llvm variants, LLVM's shared library (Debian: `apt-get install libllvm19`).

    python docs/mitsuba_rays.py assets/cornell_spheres/scene.gltf rays.bin [--runs 5]
        [--variant llvm_ad_rgb] [--json out.json]

Prints, per ray set, the best of --runs timings as M rays/s, and the share of rays that hit
(closest and any hit), to hold against bidir's answers for the same rays.
"""

import argparse
import base64
import json
import struct
import sys
import time
from pathlib import Path

import numpy as np

COMPONENT = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
SETS = ("primary", "diffuse", "shadow")


def fail(msg):
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(1)


def read_accessor(gltf, path, buffers, index):
    acc = gltf["accessors"][index]
    if "bufferView" not in acc or "sparse" in acc:
        fail(f"{path}: accessor {index} is sparse or has no buffer view (not read here)")
    view = gltf["bufferViews"][acc["bufferView"]]
    dtype = np.dtype(COMPONENT[acc["componentType"]])
    width = WIDTH[acc["type"]]
    stride = view.get("byteStride", dtype.itemsize * width)
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    data = buffers[view["buffer"]]
    rows = np.ndarray((acc["count"], width), dtype, data, start, (stride, dtype.itemsize))
    return rows.copy()


def node_matrix(node):
    if "matrix" in node:
        return np.array(node["matrix"], np.float64).reshape(4, 4).T
    t = np.array(node.get("translation", [0, 0, 0]), np.float64)
    x, y, z, w = node.get("rotation", [0, 0, 0, 1])
    s = np.array(node.get("scale", [1, 1, 1]), np.float64)
    r = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    m = np.eye(4)
    m[:3, :3] = r * s
    m[:3, 3] = t
    return m


def load_triangles(path):
    """The scene's triangles as (positions N×3 f32, faces M×3 u32), in world space."""
    path = Path(path)
    if path.suffix.lower() != ".gltf":
        fail(f"{path}: only .gltf scenes (with external or data-URI buffers) are read here")
    gltf = json.loads(path.read_text())
    buffers = []
    for b in gltf["buffers"]:
        uri = b["uri"]
        if uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            buffers.append((path.parent / uri).read_bytes())
    positions, faces, base = [], [], 0

    def visit(index, parent):
        nonlocal base
        node = gltf["nodes"][index]
        m = parent @ node_matrix(node)
        if "mesh" in node:
            for prim in gltf["meshes"][node["mesh"]]["primitives"]:
                if prim.get("mode", 4) != 4:
                    fail(f"{path}: primitive mode {prim['mode']} (only triangle lists are read here)")
                p = read_accessor(gltf, path, buffers, prim["attributes"]["POSITION"]).astype(np.float64)
                p = (p @ m[:3, :3].T + m[:3, 3]).astype(np.float32)
                if "indices" in prim:
                    f = read_accessor(gltf, path, buffers, prim["indices"]).reshape(-1, 3).astype(np.uint32)
                else:
                    f = np.arange(len(p), dtype=np.uint32).reshape(-1, 3)
                positions.append(p)
                faces.append(f + base)
                base += len(p)
        for child in node.get("children", []):
            visit(child, m)

    scene = gltf["scenes"][gltf.get("scene", 0)]
    for n in scene["nodes"]:
        visit(n, np.eye(4))
    return np.concatenate(positions), np.concatenate(faces)


def load_rays(path):
    """The three ray sets of a bidir ray file (src/bench/ray_file.rs has the layout)."""
    raw = Path(path).read_bytes()
    if len(raw) < 32 or raw[:8] != b"BIDIRRAY":
        fail(f"{path}: not a bidir ray file (no BIDIRRAY magic)")
    version, sets, n0, n1, n2, ray_bytes = struct.unpack_from("<6I", raw, 8)
    if version != 1 or sets != 3 or ray_bytes != 32:
        fail(f"{path}: version {version}, {sets} sets, {ray_bytes} bytes per ray (expected 1, 3, 32)")
    total = n0 + n1 + n2
    if len(raw) != 32 + 32 * total:
        fail(f"{path}: {len(raw)} bytes, expected {32 + 32 * total}")
    rays = np.frombuffer(raw, np.float32, 8 * total, 32).reshape(total, 8)
    out, start = {}, 0
    for name, n in zip(SETS, (n0, n1, n2)):
        out[name] = rays[start:start + n]
        start += n
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("rays")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--json")
    args = ap.parse_args()

    import drjit as dr
    import mitsuba as mi
    mi.set_variant(args.variant)

    positions, faces = load_triangles(args.scene)
    mesh = mi.Mesh("scene", len(positions), len(faces))
    params = mi.traverse(mesh)
    params["vertex_positions"] = dr.ravel(mi.TensorXf(positions))
    params["faces"] = dr.ravel(mi.TensorXu(faces))
    params.update()
    scene = mi.load_dict({"type": "scene", "mesh": mesh})

    results = {"scene": args.scene, "triangles": int(len(faces)), "variant": args.variant,
               "mitsuba": mi.__version__, "runs": args.runs, "sets": {}}
    print(f"{Path(args.scene).resolve().parent.name}: {len(faces)} triangles, Mitsuba {mi.__version__} {args.variant}, "
          f"best of {args.runs} runs")
    print(f"{'set':<10}{'rays':>10}{'closest Mrays/s':>19}{'any-hit Mrays/s':>19}{'hit share (closest/any)':>26}")
    for name, r in load_rays(args.rays).items():
        ray = mi.Ray3f(mi.Point3f(r[:, 0], r[:, 1], r[:, 2]), mi.Vector3f(r[:, 4], r[:, 5], r[:, 6]))
        ray.maxt = mi.Float(r[:, 7])
        dr.eval(ray)
        dr.sync_thread()

        def closest():
            pi = scene.ray_intersect_preliminary(ray)
            dr.eval(pi.t, pi.prim_index)
            return pi

        def any_hit():
            hit = scene.ray_test(ray)
            dr.eval(hit)
            return hit

        rates, shares = {}, {}
        for kind, query in (("closest", closest), ("any_hit", any_hit)):
            query()  # compiles the kernel; not timed
            dr.sync_thread()
            best = 0.0
            for _ in range(args.runs):
                t0 = time.perf_counter()
                out = query()
                dr.sync_thread()
                best = max(best, len(r) / (time.perf_counter() - t0))
            rates[kind] = best
            valid = out if kind == "any_hit" else out.is_valid()
            shares[kind] = float(np.count_nonzero(np.array(valid))) / len(r)
        results["sets"][name] = {"rays": int(len(r)), "closest_rays_per_second": rates["closest"],
                                 "any_hit_rays_per_second": rates["any_hit"],
                                 "closest_hit_share": shares["closest"], "any_hit_share": shares["any_hit"]}
        print(f"{name:<10}{len(r):>10}{rates['closest'] / 1e6:>19.3f}{rates['any_hit'] / 1e6:>19.3f}"
              f"{shares['closest']:>10.4f}/{shares['any_hit']:.4f}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
