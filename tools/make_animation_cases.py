#!/usr/bin/env python3
"""Writes the hard animation cases of tests/data/animation/ (deterministic; stdlib + numpy).

Each case is one .gltf with its buffer as a data URI and, unless the case animates the camera,
a fixed camera, so that its image does not follow the scene's bounds:

  joint_scale_zero      a skinned column whose upper joint scales to 0 (a singular joint matrix)
  rotation_180          rotation keys q and -q (180 degrees apart as quaternions, one rotation),
                        then a key 190 degrees on (the shorter arc turns 170 degrees back)
  cubicspline           CUBICSPLINE rotation and translation with non-zero tangents
  step                  STEP translation, rotation and scale
  eight_influences      a skinned column, every vertex on 8 joints (JOINTS_0/1, WEIGHTS_0/1)
  morph_normal_tangent  morph targets with POSITION, NORMAL and TANGENT deltas under a normal map
  weights_node_vs_mesh  one mesh with targets on two nodes: node.weights on one, mesh.weights on
                        the other, animated weights on a third
  camera_animated       the camera node flies (translation and rotation) past static boxes
  light_animated        a KHR_lights_punctual spot light moves and turns over a floor

and the bad inputs of tests/data/animation/bad/ (each one cause; rfpt render must exit 2):

  input_not_increasing  a sampler's input times fall
  output_count_mismatch a LINEAR sampler with 3 outputs for 2 input keys
  weights_wrong_count   weights output of 3 values per key for a mesh with 2 targets
  joints_out_of_range   a JOINTS_0 value 5 for a skin of 2 joints

  python3 tools/make_animation_cases.py [--out tests/data/animation]
"""

import argparse
import base64
import json
import math
import os
import struct
import zlib

import numpy as np

FLOAT, USHORT, UBYTE = 5126, 5123, 5121


class Builder:
    def __init__(self):
        self.doc = {"asset": {"version": "2.0", "generator": "rfpt tools/make_animation_cases.py"},
                    "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "meshes": [], "materials": [],
                    "accessors": [], "bufferViews": []}
        self.data = bytearray()

    def accessor(self, arr, type_, ctype=FLOAT, minmax=False, target=None):
        dt = {FLOAT: "<f4", USHORT: "<u2", UBYTE: "u1"}[ctype]
        arr = np.ascontiguousarray(arr, dtype=dt)
        self.data += b"\0" * (-len(self.data) % 4)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": arr.nbytes}
        if target:
            view["target"] = target
        self.data += arr.tobytes()
        self.doc["bufferViews"].append(view)
        count = arr.shape[0]
        a = {"bufferView": len(self.doc["bufferViews"]) - 1, "componentType": ctype, "count": int(count), "type": type_}
        if minmax:
            flat = arr.reshape(count, -1).astype(float)
            a["min"] = [float(x) for x in flat.min(axis=0)]
            a["max"] = [float(x) for x in flat.max(axis=0)]
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def material(self, color, extra=None):
        m = {"pbrMetallicRoughness": {"baseColorFactor": list(color) + [1.0], "metallicFactor": 0.0, "roughnessFactor": 0.8}}
        m.update(extra or {})
        self.doc["materials"].append(m)
        return len(self.doc["materials"]) - 1

    def mesh(self, pos, nrm, idx, material, extra_attrs=None, targets=None, weights=None, name=None):
        attrs = {"POSITION": self.accessor(pos, "VEC3", minmax=True, target=34962),
                 "NORMAL": self.accessor(nrm, "VEC3", target=34962)}
        for k, (arr, type_, ctype) in (extra_attrs or {}).items():
            attrs[k] = self.accessor(arr, type_, ctype, target=34962)
        prim = {"attributes": attrs, "indices": self.accessor(np.asarray(idx).reshape(-1), "SCALAR", USHORT, minmax=True, target=34963),
                "material": material}
        if targets:
            prim["targets"] = [{k: self.accessor(v, "VEC3", minmax=(k == "POSITION")) for k, v in t.items()} for t in targets]
        m = {"primitives": [prim]}
        if weights is not None:
            m["weights"] = list(weights)
        if name:
            m["name"] = name
        self.doc["meshes"].append(m)
        return len(self.doc["meshes"]) - 1

    def node(self, root=True, **fields):
        self.doc["nodes"].append(fields)
        i = len(self.doc["nodes"]) - 1
        if root:
            self.doc["scenes"][0]["nodes"].append(i)
        return i

    def camera(self, translation, rotation=(0, 0, 0, 1), yfov=0.75):
        self.doc.setdefault("cameras", []).append({"type": "perspective", "perspective": {"yfov": yfov, "znear": 0.05, "aspectRatio": 1.0}})
        return self.node(camera=len(self.doc["cameras"]) - 1, translation=list(translation), rotation=list(rotation), name="camera")

    def animation(self, name, channels):
        """channels: [(node, path, times, values (keys x n, or 3*keys x n), interpolation)]"""
        samplers, chans = [], []
        for node, path, times, values, interp in channels:
            values = np.asarray(values, float)
            type_ = {1: "SCALAR", 3: "VEC3", 4: "VEC4"}[values.shape[1] if values.ndim == 2 else 1]
            samplers.append({"input": self.accessor(np.asarray(times, float), "SCALAR", minmax=True),
                             "output": self.accessor(values, type_), "interpolation": interp})
            chans.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})
        self.doc.setdefault("animations", []).append({"name": name, "samplers": samplers, "channels": chans})

    def write(self, path):
        doc = dict(self.doc)
        doc["buffers"] = [{"byteLength": len(self.data),
                           "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.data)).decode("ascii")}]
        for k in [k for k, v in doc.items() if v == [] and k not in ("scenes",)]:
            del doc[k]
        with open(path, "w") as f:
            json.dump(doc, f, indent=1)
            f.write("\n")


def quat(axis, degrees):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    h = math.radians(degrees) / 2
    return [float(x) for x in axis * math.sin(h)] + [math.cos(h)]


def box(size=(1, 1, 1), centre=(0, 0, 0)):
    """24 vertices (flat normals), 12 triangles, counter-clockwise from outside."""
    s = np.asarray(size, float) / 2
    c = np.asarray(centre, float)
    pos, nrm, idx = [], [], []
    for axis in range(3):
        for sign in (-1, 1):
            n = np.zeros(3)
            n[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1
            v = np.cross(n, u)
            base = len(pos)
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                pos.append(c + s * (n + a * u + b * v))
                nrm.append(n)
            idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return np.array(pos), np.array(nrm), np.array(idx)


def column(rings=9, height=2.0, half=0.25):
    """A square prism along +Y, open ends, `rings` rings of 4 sides (flat normal per side)."""
    pos, nrm, idx = [], [], []
    sides = [((1, 0, 0), (0, 0, -1)), ((0, 0, 1), (1, 0, 0)), ((-1, 0, 0), (0, 0, 1)), ((0, 0, -1), (-1, 0, 0))]
    for n, u in sides:
        n, u = np.array(n, float), np.array(u, float)
        base = len(pos)
        for r in range(rings):
            y = height * r / (rings - 1)
            for a in (-1, 1):
                pos.append(n * half + u * half * a + np.array([0, y, 0]))
                nrm.append(n)
        for r in range(rings - 1):
            i0 = base + 2 * r
            idx += [i0, i0 + 2, i0 + 1, i0 + 1, i0 + 2, i0 + 3]
    return np.array(pos), np.array(nrm), np.array(idx)


def fix_winding(pos, nrm, idx):
    """Orders each triangle counter-clockwise about its vertices' normal."""
    t = np.asarray(idx).reshape(-1, 3).copy()
    for k, (a, b, c) in enumerate(t):
        if np.dot(np.cross(pos[b] - pos[a], pos[c] - pos[a]), nrm[a] + nrm[b] + nrm[c]) < 0:
            t[k] = (a, c, b)
    return t.reshape(-1)


def floor_mesh(b, size=6.0, y=0.0, color=(0.7, 0.7, 0.7)):
    pos = np.array([[-size, y, -size], [size, y, -size], [size, y, size], [-size, y, size]], float)
    nrm = np.tile([0.0, 1.0, 0.0], (4, 1))
    idx = fix_winding(pos, nrm, [0, 1, 2, 0, 2, 3])
    return b.mesh(pos, nrm, idx, b.material(color), name="floor")


def png_rgb(pixels):
    """8-bit RGB PNG bytes of an (h, w, 3) uint8 array."""
    h, w, _ = pixels.shape
    raw = b"".join(b"\0" + pixels[y].tobytes() for y in range(h))

    def chunk(tag, body):
        return struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


# ------------------------------------------------------------------------------------------------
# Cases


def skinned_column(b, joints_per_vertex, n_joints, material):
    """A column skinned to a chain of n_joints joints spaced along Y; returns (mesh, joint nodes)."""
    pos, nrm, idx = column(rings=13)
    idx = fix_winding(pos, nrm, idx)
    heights = np.linspace(0.0, 2.0, n_joints, endpoint=False)
    joints, weights = [], []
    for p in pos:
        d = np.abs(p[1] - heights - 0.5 * (2.0 / n_joints))
        w = np.exp(-(d / 0.45) ** 2) + 1e-3
        used = min(joints_per_vertex, n_joints)
        order = np.argsort(-w, kind="stable")[:used]
        w = w[order] / w[order].sum()
        j = list(order) + [0] * (4 * math.ceil(joints_per_vertex / 4) - used)
        ww = list(w) + [0.0] * (len(j) - used)
        joints.append(j)
        weights.append(ww)
    joints, weights = np.array(joints), np.array(weights)
    extra = {}
    for s in range(joints.shape[1] // 4):
        extra[f"JOINTS_{s}"] = (joints[:, 4 * s:4 * s + 4], "VEC4", UBYTE)
        extra[f"WEIGHTS_{s}"] = (weights[:, 4 * s:4 * s + 4], "VEC4", FLOAT)
    mesh = b.mesh(pos, nrm, idx, material, extra_attrs=extra, name="column")
    # The chain: joint k at height heights[k] in world space (local offsets between them).
    nodes = []
    for k, h in enumerate(heights):
        local_y = h - (heights[k - 1] if k else 0.0)
        nodes.append(b.node(root=(k == 0), translation=[0.0, float(local_y), 0.0], name=f"joint{k}"))
        if k:
            b.doc["nodes"][nodes[k - 1]]["children"] = [nodes[k]]
    ibm = np.stack([np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, -h, 0, 1]], float) for h in heights])  # column-major
    b.doc.setdefault("skins", []).append({"joints": nodes, "inverseBindMatrices": b.accessor(ibm.reshape(-1, 16), "MAT4")})
    # The skinned node sits off the origin: its own transform must be ignored.
    b.node(mesh=mesh, skin=len(b.doc["skins"]) - 1, translation=[3.0, 0.0, 0.0], name="skinned")
    return mesh, nodes


def case_joint_scale_zero():
    b = Builder()
    b.camera([0.0, 1.0, 5.0])
    _, joints = skinned_column(b, 4, 2, b.material((0.8, 0.3, 0.2)))
    b.animation("collapse", [(joints[1], "scale", [0.0, 1.0], [[1, 1, 1], [0, 0, 0]], "LINEAR"),
                             (joints[0], "rotation", [0.0, 1.0], [quat((0, 0, 1), 0), quat((0, 0, 1), 30)], "LINEAR")])
    return b


def l_shape(b, material):
    """An asymmetric L of two boxes, so that every rotation shows."""
    p1, n1, i1 = box((1.2, 0.3, 0.3), (0.45, 0, 0))
    p2, n2, i2 = box((0.3, 0.9, 0.3), (-0.0, 0.6, 0))
    return b.mesh(np.vstack([p1, p2]), np.vstack([n1, n2]), fix_winding(np.vstack([p1, p2]), np.vstack([n1, n2]), np.concatenate([i1, i2 + 24])),
                  material, name="L")


def case_rotation_180():
    b = Builder()
    b.camera([0.0, 0.0, 4.0])
    node = b.node(mesh=l_shape(b, b.material((0.2, 0.6, 0.8))), name="L")
    q0 = quat((0, 0, 1), 40)
    # q0 to -q0: 180 degrees apart as quaternions, one rotation: the shorter arc stands still
    # where a slerp without the sign test spins the L once round. Then 190 degrees on about Z:
    # the shorter arc turns 170 degrees back.
    b.animation("turn", [(node, "rotation", [0.0, 1.0, 2.0], [q0, [-x for x in q0], quat((0, 0, 1), 230)], "LINEAR")])
    return b


def case_cubicspline():
    b = Builder()
    b.camera([0.0, 0.3, 5.0])
    node = b.node(mesh=l_shape(b, b.material((0.8, 0.7, 0.2))), name="L")
    times = [0.0, 1.0, 2.5]
    t_vals = [[-1.0, 0.0, 0.0], [0.5, 0.6, -0.5], [1.0, -0.4, 0.3]]
    r_vals = [quat((0, 1, 0), 0), quat((1, 1, 0), 80), quat((0, 0, 1), -60)]
    tv, rv = [], []
    for k in range(3):
        tv += [[0.3 * k - 0.5, 1.0, -0.2], t_vals[k], [0.8 - 0.2 * k, -0.6, 0.4]]
        rv += [[0.1 * k, -0.2, 0.3, 0.05], r_vals[k], [-0.3, 0.1 * k, 0.2, -0.1]]
    b.animation("spline", [(node, "translation", times, tv, "CUBICSPLINE"), (node, "rotation", times, rv, "CUBICSPLINE")])
    return b


def case_step():
    b = Builder()
    b.camera([0.0, 0.3, 5.0])
    node = b.node(mesh=l_shape(b, b.material((0.4, 0.8, 0.3))), name="L")
    times = [0.0, 0.5, 1.0, 1.5]
    b.animation("steps", [(node, "translation", times, [[-1, 0, 0], [0.8, 0.2, 0], [0, -0.7, 0], [0.5, 0.5, -1]], "STEP"),
                          (node, "rotation", times, [quat((0, 0, 1), 0), quat((0, 0, 1), 70), quat((1, 0, 0), 120), quat((0, 1, 0), 45)], "STEP"),
                          (node, "scale", times, [[1, 1, 1], [1.5, 0.5, 1], [0.6, 1.4, 1], [1, 1, 2]], "STEP")])
    return b


def case_eight_influences():
    b = Builder()
    b.camera([0.0, 1.0, 5.0])
    _, joints = skinned_column(b, 8, 8, b.material((0.7, 0.5, 0.9)))
    chans = []
    for k, j in enumerate(joints[1:], 1):
        axis = (0, 0, 1) if k % 2 else (1, 0, 0)
        chans.append((j, "rotation", [0.0, 2.0], [quat(axis, 0), quat(axis, 14 * (1 if k % 3 else -1))], "LINEAR"))
    b.animation("bend", chans)
    return b


def normal_map_png():
    """16x16 tangent-space normal map: bumps tilted along +U, so the tangent's direction shows."""
    px = np.zeros((16, 16, 3), np.uint8)
    for y in range(16):
        for x in range(16):
            nx = 0.6 * math.sin(2 * math.pi * x / 8)
            ny = 0.2 * math.cos(2 * math.pi * y / 16)
            n = np.array([nx, ny, 1.0])
            n /= np.linalg.norm(n)
            px[y, x] = np.round((n * 0.5 + 0.5) * 255)
    return png_rgb(px)


def case_morph_normal_tangent():
    b = Builder()
    b.camera([0.0, 0.0, 3.2])
    n = 9
    pos, nrm, tan, uv, idx = [], [], [], [], []
    for j in range(n):
        for i in range(n):
            u, v = i / (n - 1), j / (n - 1)
            pos.append([2 * u - 1, 2 * v - 1, 0.0])
            nrm.append([0, 0, 1])
            tan.append([1, 0, 0, 1])
            uv.append([u * 2, v * 2])
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            idx += [a, a + 1, a + n + 1, a, a + n + 1, a + n]
    pos, nrm, tan, uv = map(lambda x: np.array(x, float), (pos, nrm, tan, uv))
    # Target 0 bulges the sheet and tilts its normals; target 1 turns the tangents in the plane.
    p0 = np.zeros_like(pos)
    p0[:, 2] = 0.6 * np.cos(pos[:, 0] * math.pi / 2) * np.cos(pos[:, 1] * math.pi / 2)
    n0 = np.zeros_like(pos)
    n0[:, 0] = 0.9 * np.sin(pos[:, 0] * math.pi / 2)
    n0[:, 1] = 0.9 * np.sin(pos[:, 1] * math.pi / 2)
    t1 = np.zeros_like(pos)
    t1[:, 0] = -0.8
    t1[:, 1] = 1.2
    png = normal_map_png()
    b.data += b"\0" * (-len(b.data) % 4)
    b.doc["bufferViews"].append({"buffer": 0, "byteOffset": len(b.data), "byteLength": len(png)})
    b.data += png
    b.doc["images"] = [{"bufferView": len(b.doc["bufferViews"]) - 1, "mimeType": "image/png"}]
    b.doc["samplers"] = [{"magFilter": 9729, "minFilter": 9729, "wrapS": 10497, "wrapT": 10497}]
    b.doc["textures"] = [{"source": 0, "sampler": 0}]
    mat = b.material((0.8, 0.8, 0.8), {"normalTexture": {"index": 0, "scale": 1.0}})
    b.doc["materials"][mat]["pbrMetallicRoughness"].update({"metallicFactor": 1.0, "roughnessFactor": 0.35})
    mesh = b.mesh(pos, nrm, idx, mat, extra_attrs={"TANGENT": (tan, "VEC4", FLOAT), "TEXCOORD_0": (uv, "VEC2", FLOAT)},
                  targets=[{"POSITION": p0, "NORMAL": n0}, {"TANGENT": t1}], weights=[0.0, 0.0], name="sheet")
    node = b.node(mesh=mesh, rotation=quat((1, 0, 0), -25), name="sheet")
    b.animation("morph", [(node, "weights", [0.0, 1.0, 2.0], [[0.0], [0.0], [1.0], [0.3], [0.4], [1.0]], "LINEAR")])
    return b


def case_weights_node_vs_mesh():
    b = Builder()
    b.camera([0.0, 0.0, 5.0])
    pos, nrm, idx = box((0.8, 0.8, 0.8))
    grow_x = np.zeros_like(pos)
    grow_x[:, 0] = np.sign(pos[:, 0]) * 0.5
    grow_y = np.zeros_like(pos)
    grow_y[:, 1] = np.sign(pos[:, 1]) * 0.5
    mesh = b.mesh(pos, nrm, fix_winding(pos, nrm, idx), b.material((0.9, 0.6, 0.3)),
                  targets=[{"POSITION": grow_x}, {"POSITION": grow_y}], weights=[1.0, 0.0], name="box")
    b.node(mesh=mesh, translation=[-1.4, 0, 0], weights=[0.0, 1.0], name="node_weights")
    b.node(mesh=mesh, translation=[0.0, 0, 0], name="mesh_weights")
    animated = b.node(mesh=mesh, translation=[1.4, 0, 0], weights=[0.0, 0.0], name="animated_weights")
    b.animation("grow", [(animated, "weights", [0.0, 1.0], [[0.0], [0.0], [0.7], [0.7]], "LINEAR")])
    return b


def static_boxes(b):
    for k, (c, col) in enumerate([((0, 0.5, 0), (0.8, 0.2, 0.2)), ((1.5, 0.3, -1), (0.2, 0.8, 0.2)), ((-1.4, 0.7, -0.6), (0.2, 0.3, 0.9))]):
        pos, nrm, idx = box((0.8, 2 * c[1], 0.8))
        b.node(mesh=b.mesh(pos, nrm, fix_winding(pos, nrm, idx), b.material(col)), translation=list(c), name=f"box{k}")
    b.node(mesh=floor_mesh(b), name="floor")


def case_camera_animated():
    b = Builder()
    static_boxes(b)
    cam = b.camera([0.0, 1.5, 6.0], quat((1, 0, 0), -10))
    b.animation("fly", [(cam, "translation", [0.0, 2.0], [[-3.0, 1.5, 5.0], [3.0, 2.5, 4.0]], "LINEAR"),
                        (cam, "rotation", [0.0, 2.0], [quat((0, 1, 0), -30), quat((0, 1, 0), 35)], "LINEAR")])
    return b


def case_light_animated():
    b = Builder()
    static_boxes(b)
    b.camera([0.0, 3.0, 6.5], quat((1, 0, 0), -22))
    b.doc["extensionsUsed"] = ["KHR_lights_punctual"]
    b.doc["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"type": "spot", "color": [1.0, 0.95, 0.9], "intensity": 60.0, "spot": {"innerConeAngle": 0.25, "outerConeAngle": 0.6}}]}}
    light = b.node(extensions={"KHR_lights_punctual": {"light": 0}}, translation=[0, 3, 0], rotation=quat((1, 0, 0), -90), name="spot")
    b.animation("sweep", [(light, "translation", [0.0, 2.0], [[-2.0, 3.0, 1.0], [2.0, 2.5, -1.0]], "LINEAR"),
                          (light, "rotation", [0.0, 2.0], [quat((1, 0, 0), -90), quat((1, 0.5, 0), -60)], "LINEAR")])
    return b


# ------------------------------------------------------------------------------------------------
# Bad inputs


def bad_base():
    b = Builder()
    b.camera([0.0, 0.0, 4.0])
    node = b.node(mesh=l_shape(b, b.material((0.5, 0.5, 0.5))), name="L")
    return b, node


def bad_input_not_increasing():
    b, node = bad_base()
    b.animation("falling_times", [(node, "translation", [0.0, 1.0, 0.5], [[0, 0, 0], [1, 0, 0], [2, 0, 0]], "LINEAR")])
    return b


def bad_output_count_mismatch():
    b, node = bad_base()
    b.animation("too_many_outputs", [(node, "translation", [0.0, 1.0], [[0, 0, 0], [1, 0, 0], [2, 0, 0]], "LINEAR")])
    return b


def bad_weights_wrong_count():
    b = Builder()
    b.camera([0.0, 0.0, 5.0])
    pos, nrm, idx = box()
    d = np.zeros_like(pos)
    d[:, 0] = pos[:, 0]
    mesh = b.mesh(pos, nrm, fix_winding(pos, nrm, idx), b.material((0.5, 0.5, 0.5)), targets=[{"POSITION": d}, {"POSITION": -d}])
    node = b.node(mesh=mesh)
    b.animation("three_weights", [(node, "weights", [0.0, 1.0], [[0], [0], [0], [1], [1], [1]], "LINEAR")])
    return b


def bad_joints_out_of_range():
    b = Builder()
    b.camera([0.0, 1.0, 5.0])
    skinned_column(b, 4, 2, b.material((0.5, 0.5, 0.5)))
    mesh = b.doc["meshes"][0]["primitives"][0]
    acc = b.doc["accessors"][mesh["attributes"]["JOINTS_0"]]
    view = b.doc["bufferViews"][acc["bufferView"]]
    b.data[view["byteOffset"]] = 5  # vertex 0's first joint; its weight is the largest, so not 0
    return b


CASES = {"joint_scale_zero": case_joint_scale_zero, "rotation_180": case_rotation_180, "cubicspline": case_cubicspline,
         "step": case_step, "eight_influences": case_eight_influences, "morph_normal_tangent": case_morph_normal_tangent,
         "weights_node_vs_mesh": case_weights_node_vs_mesh, "camera_animated": case_camera_animated,
         "light_animated": case_light_animated}
BAD = {"input_not_increasing": bad_input_not_increasing, "output_count_mismatch": bad_output_count_mismatch,
       "weights_wrong_count": bad_weights_wrong_count, "joints_out_of_range": bad_joints_out_of_range}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "data", "animation"))
    args = ap.parse_args()
    os.makedirs(os.path.join(args.out, "bad"), exist_ok=True)
    for name, make in CASES.items():
        make().write(os.path.join(args.out, name + ".gltf"))
    for name, make in BAD.items():
        make().write(os.path.join(args.out, "bad", name + ".gltf"))
    print(f"wrote {len(CASES)} cases and {len(BAD)} bad inputs to {os.path.normpath(args.out)}")


if __name__ == "__main__":
    main()
