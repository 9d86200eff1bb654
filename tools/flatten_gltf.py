#!/usr/bin/env python3
"""Bakes a glTF scene's mesh instances into world space and joins them into one mesh.

The scene-complexity baseline ("2CylinderEngine flattened into one 121k-triangle mesh"): every triangle
list primitive of every mesh node is transformed by its node's world matrix (normals by the
inverse transpose, winding flipped under a mirroring transform) and appended to one mesh, either
one primitive per material (default: how glTF tools join meshes) or, with --one-primitive, one
primitive with the first material.  Meshes named in --keep (e.g. a light) stay nodes of their own;
cameras are kept.  POSITION, NORMAL and indices only (the suite's scenes have no textures).

  python3 tools/flatten_gltf.py build/bench_scenes/engine.gltf build/bench_scenes/engine_flat.gltf --keep suite_light
"""

import argparse
import base64
import json
import os
import struct
import sys

import numpy as np

CTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def read_accessor(doc, bufs, i):
    a = doc["accessors"][i]
    bv = doc["bufferViews"][a["bufferView"]]
    dt = np.dtype(CTYPES[a["componentType"]])
    n = NCOMP[a["type"]]
    stride = bv.get("byteStride", dt.itemsize * n)
    start = bv.get("byteOffset", 0) + a.get("byteOffset", 0)
    raw = bufs[bv["buffer"]]
    out = np.empty((a["count"], n), dt)
    for k in range(a["count"]):
        out[k] = np.frombuffer(raw, dt, n, start + k * stride)
    return out


def node_matrix(n):
    if "matrix" in n:
        return np.array(n["matrix"], np.float64).reshape(4, 4).T
    t = np.eye(4)
    t[:3, 3] = n.get("translation", [0, 0, 0])
    x, y, z, w = n.get("rotation", [0, 0, 0, 1])
    r = np.eye(4)
    r[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    s = np.diag(list(n.get("scale", [1, 1, 1])) + [1])
    return t @ r @ s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("src")
    ap.add_argument("dst")
    ap.add_argument("--keep", default="", help="comma list of mesh names left as nodes of their own")
    ap.add_argument("--one-primitive", action="store_true", help="one primitive (the first material) instead of one per material")
    a = ap.parse_args()
    keep = set(filter(None, a.keep.split(",")))
    base = os.path.dirname(os.path.abspath(a.src))
    doc = json.load(open(a.src, encoding="utf-8"))
    bufs = []
    for b in doc["buffers"]:
        if b["uri"].startswith("data:"):
            bufs.append(base64.b64decode(b["uri"].split(",", 1)[1]))
        else:
            with open(os.path.join(base, b["uri"]), "rb") as f:
                bufs.append(f.read())

    groups = {}  # material -> (positions, normals, indices) lists
    kept_nodes, camera_nodes = [], []

    def visit(ni, parent):
        n = doc["nodes"][ni]
        m = parent @ node_matrix(n)
        if "camera" in n:
            camera_nodes.append((n, m))
        if "mesh" in n:
            mesh = doc["meshes"][n["mesh"]]
            if mesh.get("name") in keep:
                kept_nodes.append((n["mesh"], m))
            else:
                nm = np.linalg.inv(m[:3, :3]).T
                flip = np.linalg.det(m[:3, :3]) < 0
                for p in mesh["primitives"]:
                    if p.get("mode", 4) != 4:
                        sys.exit(f"{a.src}: mesh {mesh.get('name')}: only triangle lists are flattened")
                    pos = read_accessor(doc, bufs, p["attributes"]["POSITION"]).astype(np.float64)
                    nor = read_accessor(doc, bufs, p["attributes"]["NORMAL"]).astype(np.float64)
                    idx = (read_accessor(doc, bufs, p["indices"]).reshape(-1) if "indices" in p
                           else np.arange(len(pos))).astype(np.int64).reshape(-1, 3)
                    if flip:
                        idx = idx[:, [0, 2, 1]]
                    wp = pos @ m[:3, :3].T + m[:3, 3]
                    wn = nor @ nm.T
                    wn /= np.maximum(np.linalg.norm(wn, axis=1, keepdims=True), 1e-30)
                    key = 0 if a.one_primitive else p.get("material", -1)
                    g = groups.setdefault(key, [[], [], [], 0, p.get("material")])
                    g[0].append(wp)
                    g[1].append(wn)
                    g[2].append(idx + g[3])
                    g[3] += len(wp)
        for c in n.get("children", []):
            visit(c, m)

    for r in doc["scenes"][doc.get("scene", 0)]["nodes"]:
        visit(r, np.eye(4))

    blob = bytearray()
    out = {"asset": {"version": "2.0", "generator": "rfpt tools/flatten_gltf.py"}, "scene": 0, "scenes": [{"nodes": []}],
           "nodes": [], "meshes": [], "accessors": [], "bufferViews": [], "materials": doc.get("materials", []),
           "buffers": []}
    for k in ("extensionsUsed", "cameras"):
        if k in doc:
            out[k] = doc[k]

    def add(arr, target, typ, minmax=False):
        while len(blob) % 4:
            blob.append(0)
        data = np.ascontiguousarray(arr).tobytes()
        out["bufferViews"].append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data), "target": target})
        blob.extend(data)
        acc = {"bufferView": len(out["bufferViews"]) - 1, "componentType": 5126 if arr.dtype == np.float32 else 5125,
               "count": len(arr), "type": typ}
        if minmax:
            acc["min"] = arr.min(axis=0).tolist()
            acc["max"] = arr.max(axis=0).tolist()
        out["accessors"].append(acc)
        return len(out["accessors"]) - 1

    prims = []
    tris = 0
    for key, (ps, ns, ix, _, mat) in groups.items():
        p = np.concatenate(ps).astype(np.float32)
        nn = np.concatenate(ns).astype(np.float32)
        ii = np.concatenate(ix).astype(np.uint32).reshape(-1)
        tris += len(ii) // 3
        prim = {"attributes": {"POSITION": add(p, 34962, "VEC3", True), "NORMAL": add(nn, 34962, "VEC3")},
                "indices": add(ii, 34963, "SCALAR"), "mode": 4}
        if mat is not None:
            prim["material"] = mat
        prims.append(prim)
    out["meshes"].append({"name": "flattened", "primitives": prims})
    out["nodes"].append({"mesh": 0})
    out["scenes"][0]["nodes"].append(0)
    # Kept meshes (copied with their accessors) and cameras, at their world matrices.
    for mi, m in kept_nodes:
        mesh = json.loads(json.dumps(doc["meshes"][mi]))
        for p in mesh["primitives"]:
            for att, acc in list(p["attributes"].items()):
                arr = read_accessor(doc, bufs, acc)
                p["attributes"][att] = add(arr.astype(np.float32), 34962, doc["accessors"][acc]["type"], att == "POSITION")
            if "indices" in p:
                p["indices"] = add(read_accessor(doc, bufs, p["indices"]).reshape(-1).astype(np.uint32), 34963, "SCALAR")
        out["meshes"].append(mesh)
        out["nodes"].append({"mesh": len(out["meshes"]) - 1, "matrix": m.T.reshape(-1).tolist()})
        out["scenes"][0]["nodes"].append(len(out["nodes"]) - 1)
    for n, m in camera_nodes:
        out["nodes"].append({"camera": n["camera"], "matrix": m.T.reshape(-1).tolist()})
        out["scenes"][0]["nodes"].append(len(out["nodes"]) - 1)
    bin_name = os.path.splitext(os.path.basename(a.dst))[0] + ".bin"
    out["buffers"].append({"uri": bin_name, "byteLength": len(blob)})
    with open(os.path.join(os.path.dirname(os.path.abspath(a.dst)), bin_name), "wb") as f:
        f.write(blob)
    with open(a.dst, "w", encoding="utf-8") as f:
        json.dump(out, f)
    print(f"{a.dst}: {tris} triangles in one mesh of {len(prims)} primitive(s); {len(kept_nodes)} kept mesh node(s)")


if __name__ == "__main__":
    main()
