#!/usr/bin/env python3
"""Poses a glTF 2.0 file at a time and writes it as a static glTF: the independent reference
for rfpt's animation, skinning and morph-target evaluation.

Written from the glTF 2.0 specification (3.7 skins, 3.8 morph targets, 3.11 animations,
Appendix C interpolation), in double precision, apart from the engine's code:

* animations: STEP, LINEAR (rotations: slerp along the shorter arc), CUBICSPLINE (Hermite,
  tangents scaled by the key interval; rotations normalised); the value is clamped before the
  first and after the last key. `--animation all` plays every animation together; on a
  conflict (two channels on one node's path) the later one in the file wins.
* morph targets: POSITION / NORMAL / TANGENT deltas, weighted by the animated weights, else
  node.weights, else mesh.weights.
* skins: joint matrix = world(joint) x inverseBindMatrix; JOINTS_n / WEIGHTS_n for every n;
  the skinned mesh node's own transform is ignored (3.7.3). Positions by the blended matrix,
  normals by its inverse transpose (renormalised), tangents by the blended matrix (xyz, w kept).
  Skin weights are used as stored: the spec says their sum SHOULD be 1, and asks for no fixing.

The output has no animations, skins or targets: deformed meshes are baked (skinned ones in world
space under an identity root node, morph-only ones in their node's local space), rigid nodes
carry their posed TRS, and cameras and KHR_lights_punctual nodes sit where the pose puts them.
Materials, textures, samplers and images are kept (image files are referenced by a URI relative
to the output).

  python3 tools/gltf_pose.py FILE.gltf|FILE.glb --time T [--animation all|none|NAME|INDEX]
                             --out posed.gltf [--bin]        # or --print-nodes

Bad input is one line on stderr naming the file and the cause, exit status 2, nothing written.
"""

import argparse
import base64
import json
import math
import os
import struct
import sys
import urllib.parse

import numpy as np

CTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
# The spec's decoding of normalized integers (3.11 "Animations" and 3.6.2.1): c / max, clamped at -1.
NORM_DIV = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0, 5125: 4294967295.0}


class InputError(Exception):
    pass


# ------------------------------------------------------------------------------------------------
# Reading


class Gltf:
    def __init__(self, path):
        self.path = path
        self.dir = os.path.dirname(os.path.abspath(path))
        try:
            with open(path, "rb") as f:
                data = f.read()
        except OSError as e:
            raise InputError(f"cannot read: {e.strerror}")
        self.glb_bin = None
        if data[:4] == b"glTF":
            if len(data) < 20:
                raise InputError("truncated GLB header")
            _, version, length = struct.unpack_from("<III", data, 0)
            if version != 2:
                raise InputError(f"GLB version {version}, not 2")
            off, js = 12, None
            while off + 8 <= min(length, len(data)):
                clen, ctype = struct.unpack_from("<II", data, off)
                chunk = data[off + 8:off + 8 + clen]
                if ctype == 0x4E4F534A:
                    js = chunk
                elif ctype == 0x004E4942 and self.glb_bin is None:
                    self.glb_bin = chunk
                off += 8 + clen + (-clen % 4)
            if js is None:
                raise InputError("GLB without a JSON chunk")
            data = js
        try:
            self.doc = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise InputError(f"not glTF JSON: {e}")
        self.buffers = []
        for i, b in enumerate(self.doc.get("buffers", [])):
            uri = b.get("uri")
            if uri is None:
                if self.glb_bin is None:
                    raise InputError(f"buffer {i} has no uri and there is no GLB BIN chunk")
                blob = self.glb_bin
            elif uri.startswith("data:"):
                try:
                    blob = base64.b64decode(uri.split(",", 1)[1])
                except Exception:
                    raise InputError(f"buffer {i}: bad data URI")
            else:
                p = os.path.join(self.dir, urllib.parse.unquote(uri))
                try:
                    with open(p, "rb") as f:
                        blob = f.read()
                except OSError as e:
                    raise InputError(f"buffer {i}: cannot read '{uri}': {e.strerror}")
            if len(blob) < b.get("byteLength", 0):
                raise InputError(f"buffer {i} holds {len(blob)} bytes, fewer than its byteLength {b['byteLength']}")
            self.buffers.append(blob)
        self._cache = {}

    def accessor(self, i, what="accessor"):
        """Accessor i as float64 (count, components), normalized integers decoded."""
        if i in self._cache:
            return self._cache[i]
        accs = self.doc.get("accessors", [])
        if not isinstance(i, int) or not 0 <= i < len(accs):
            raise InputError(f"{what} names accessor {i} of {len(accs)}")
        a = accs[i]
        ct, n, count = a["componentType"], NCOMP[a["type"]], a["count"]
        dt = np.dtype(CTYPES[ct]).newbyteorder("<")
        if "bufferView" in a:
            raw = self._view_elements(a["bufferView"], a.get("byteOffset", 0), dt, n, count, f"accessor {i}")
        else:
            raw = np.zeros((count, n), dtype=dt)
        if "sparse" in a:
            raw = raw.copy()
            s = a["sparse"]
            idx = self._view_elements(s["indices"]["bufferView"], s["indices"].get("byteOffset", 0),
                                      np.dtype(CTYPES[s["indices"]["componentType"]]).newbyteorder("<"), 1, s["count"],
                                      f"accessor {i} sparse indices")[:, 0].astype(np.int64)
            val = self._view_elements(s["values"]["bufferView"], s["values"].get("byteOffset", 0), dt, n, s["count"],
                                      f"accessor {i} sparse values")
            if idx.size and (idx.min() < 0 or idx.max() >= count):
                raise InputError(f"accessor {i}: sparse index out of range")
            raw[idx] = val
        out = raw.astype(np.float64)
        if a.get("normalized") and ct != 5126:
            out = np.maximum(out / NORM_DIV[ct], -1.0)
        self._cache[i] = out
        return out

    def raw_accessor(self, i):
        """Accessor i in its own component type (indices, JOINTS)."""
        a = self.doc["accessors"][i]
        dt = np.dtype(CTYPES[a["componentType"]]).newbyteorder("<")
        n = NCOMP[a["type"]]
        if "bufferView" not in a:
            return np.zeros((a["count"], n), dtype=dt)
        if "sparse" in a:
            return self.accessor(i).astype(dt) if not a.get("normalized") else None
        return self._view_elements(a["bufferView"], a.get("byteOffset", 0), dt, n, a["count"], f"accessor {i}")

    def _view_elements(self, view, offset, dt, n, count, what):
        views = self.doc.get("bufferViews", [])
        if not 0 <= view < len(views):
            raise InputError(f"{what} names bufferView {view} of {len(views)}")
        bv = views[view]
        buf = self.buffers[bv["buffer"]]
        start = bv.get("byteOffset", 0) + offset
        elem = dt.itemsize * n
        stride = bv.get("byteStride", 0) or elem
        if count == 0:
            return np.zeros((0, n), dtype=dt)
        end = start + stride * (count - 1) + elem
        if end > bv.get("byteOffset", 0) + bv["byteLength"] or end > len(buf):
            raise InputError(f"{what} reads past its bufferView")
        if stride == elem:
            return np.frombuffer(buf, dtype=dt, count=count * n, offset=start).reshape(count, n)
        rows = np.lib.stride_tricks.as_strided(np.frombuffer(buf, dtype=np.uint8, offset=start),
                                               shape=(count, elem), strides=(stride, 1))
        return np.frombuffer(rows.copy().tobytes(), dtype=dt).reshape(count, n)


# ------------------------------------------------------------------------------------------------
# Math


def quat_to_mat3(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def trs_matrix(t, r, s):
    m = np.eye(4)
    m[:3, :3] = quat_to_mat3(np.asarray(r, float) / max(np.linalg.norm(r), 1e-300)) * np.asarray(s, float)[None, :]
    m[:3, 3] = t
    return m


def slerp(q0, q1, u):
    d = float(np.dot(q0, q1))
    if d < 0:  # the shorter arc: q and -q are one rotation
        q1, d = -q1, -d
    a = math.acos(min(1.0, d))
    if a < 1e-9:
        q = (1 - u) * q0 + u * q1
    else:
        q = (math.sin(a * (1 - u)) * q0 + math.sin(a * u) * q1) / math.sin(a)
    return q / np.linalg.norm(q)


# ------------------------------------------------------------------------------------------------
# Animation (3.11, Appendix C)


def sample(interp, times, values, t, rotation):
    """values: (keys, n) for STEP/LINEAR, (3 * keys, n) for CUBICSPLINE (a, v, b per key)."""
    cubic = interp == "CUBICSPLINE"
    n = len(times)

    def v(k):
        return values[3 * k + 1] if cubic else values[k]

    if t <= times[0] or n == 1:
        out = v(0).copy()
    elif t >= times[-1]:
        out = v(n - 1).copy()
    else:
        k = int(np.searchsorted(times, t, side="right")) - 1
        td = times[k + 1] - times[k]
        u = (t - times[k]) / td
        if interp == "STEP":
            out = v(k).copy()
        elif interp == "LINEAR":
            out = slerp(v(k), v(k + 1), u) if rotation else (1 - u) * v(k) + u * v(k + 1)
        else:
            p0, b0, a1, p1 = values[3 * k + 1], values[3 * k + 2], values[3 * k + 3], values[3 * k + 4]
            u2, u3 = u * u, u * u * u
            out = ((2 * u3 - 3 * u2 + 1) * p0 + td * (u3 - 2 * u2 + u) * b0 + (-2 * u3 + 3 * u2) * p1 + td * (u3 - u2) * a1)
    if rotation:
        out = out / np.linalg.norm(out)
    return out


def target_count(doc, node):
    mesh = doc["meshes"][node["mesh"]] if "mesh" in node else None
    if mesh is None:
        return 0
    return max((len(p.get("targets", [])) for p in mesh["primitives"]), default=0)


def select_animations(doc, selection):
    anims = doc.get("animations", [])
    if selection == "all":
        return list(range(len(anims)))
    if selection == "none":
        return []
    for i, a in enumerate(anims):
        if a.get("name") == selection:
            return [i]
    if selection.isdigit() and int(selection) < len(anims):
        return [int(selection)]
    raise InputError(f"no animation '{selection}' (the file has {len(anims)})")


def evaluate_animations(g, selection, t):
    """{(node, path): value} of the selected animations at time t; every animation is checked."""
    doc = g.doc
    nodes = doc.get("nodes", [])
    chosen = set(select_animations(doc, selection))
    posed = {}
    for ai, anim in enumerate(doc.get("animations", [])):
        label = f"animation {ai}" + (f" '{anim['name']}'" if anim.get("name") else "")
        samplers = anim.get("samplers", [])
        for ci, ch in enumerate(anim.get("channels", [])):
            si = ch.get("sampler")
            if not isinstance(si, int) or not 0 <= si < len(samplers):
                raise InputError(f"{label} channel {ci} names sampler {si} of {len(samplers)}")
            target = ch.get("target", {})
            ni, path = target.get("node"), target.get("path")
            if ni is None:
                continue  # channels without a node are for extensions
            if not isinstance(ni, int) or not 0 <= ni < len(nodes):
                raise InputError(f"{label} channel {ci} targets node {ni} of {len(nodes)}")
            if path not in ("translation", "rotation", "scale", "weights"):
                raise InputError(f"{label} channel {ci}: unknown path '{path}'")
            s = samplers[si]
            interp = s.get("interpolation", "LINEAR")
            if interp not in ("STEP", "LINEAR", "CUBICSPLINE"):
                raise InputError(f"{label} sampler {si}: unknown interpolation '{interp}'")
            times = g.accessor(s["input"], f"{label} sampler {si} input")[:, 0]
            if times.size == 0 or not np.all(np.isfinite(times)):
                raise InputError(f"{label} sampler {si}: input times are empty or not finite")
            if times.size > 1 and not np.all(np.diff(times) > 0):
                raise InputError(f"{label} sampler {si}: input times are not strictly increasing")
            values = g.accessor(s["output"], f"{label} sampler {si} output")
            if not np.all(np.isfinite(values)):
                raise InputError(f"{label} sampler {si}: output values are not finite")
            per_key = 3 if interp == "CUBICSPLINE" else 1
            if path == "weights":
                nt = target_count(doc, nodes[ni])
                if nt == 0:
                    raise InputError(f"{label} channel {ci} animates the weights of node {ni}, which has no morph targets")
                if values.shape[1] != 1 or values.shape[0] != per_key * times.size * nt:
                    raise InputError(f"{label} sampler {si}: {values.shape[0]} weight outputs for {times.size} keys x "
                                     f"{nt} morph targets{' x 3' if per_key == 3 else ''}")
                values = values.reshape(per_key * times.size, nt)
            else:
                want = 4 if path == "rotation" else 3
                if values.shape[1] != want:
                    raise InputError(f"{label} sampler {si}: {path} output has {values.shape[1]} components, not {want}")
                if values.shape[0] != per_key * times.size:
                    raise InputError(f"{label} sampler {si}: {values.shape[0]} outputs for {times.size} input keys"
                                     f"{' (CUBICSPLINE needs 3 per key)' if per_key == 3 else ''}")
                if "matrix" in nodes[ni]:
                    raise InputError(f"{label} channel {ci} animates node {ni}, which has a matrix")
            if ai in chosen:
                posed[(ni, path)] = sample(interp, times, values, t, path == "rotation")
    return posed


# ------------------------------------------------------------------------------------------------
# Pose


def local_matrices(doc, posed):
    out, trs = [], []
    for i, n in enumerate(doc.get("nodes", [])):
        if "matrix" in n:
            out.append(np.array(n["matrix"], float).reshape(4, 4).T)  # column-major
            trs.append(None)
            continue
        t = posed.get((i, "translation"), np.array(n.get("translation", [0, 0, 0]), float))
        r = posed.get((i, "rotation"), np.array(n.get("rotation", [0, 0, 0, 1]), float))
        s = posed.get((i, "scale"), np.array(n.get("scale", [1, 1, 1]), float))
        out.append(trs_matrix(t, r, s))
        trs.append((t, r, s))
    return out, trs


def world_matrices(doc, local):
    nodes = doc.get("nodes", [])
    parent = [-1] * len(nodes)
    for i, n in enumerate(nodes):
        for c in n.get("children", []):
            if not 0 <= c < len(nodes) or parent[c] != -1:
                raise InputError(f"node {i} has a bad or second-parented child {c}")
            parent[c] = i
    world = [None] * len(nodes)

    def get(i, depth=0):
        if world[i] is None:
            if depth > len(nodes):
                raise InputError("the node hierarchy has a cycle")
            world[i] = local[i] if parent[i] < 0 else get(parent[i], depth + 1) @ local[i]
        return world[i]

    for i in range(len(nodes)):
        get(i)
    return world


def morph_weights(doc, ni, posed):
    node = doc["nodes"][ni]
    mesh = doc["meshes"][node["mesh"]]
    nt = target_count(doc, node)
    if (ni, "weights") in posed:
        return np.asarray(posed[(ni, "weights")], float)
    w = node.get("weights", mesh.get("weights"))
    return np.array(w if w is not None else [0.0] * nt, float)


def deform_primitive(g, prim, weights, joint_mats, label):
    attrs = prim["attributes"]
    pos = g.accessor(attrs["POSITION"], f"{label} POSITION").copy()
    nrm = g.accessor(attrs["NORMAL"], f"{label} NORMAL").copy() if "NORMAL" in attrs else None
    tan = g.accessor(attrs["TANGENT"], f"{label} TANGENT").copy() if "TANGENT" in attrs else None
    targets = prim.get("targets", [])
    if targets and len(weights) != len(targets):
        raise InputError(f"{label}: {len(weights)} morph weights for {len(targets)} targets")
    for w, tgt in zip(weights, targets):
        if w == 0.0:
            continue
        if "POSITION" in tgt:
            pos += w * g.accessor(tgt["POSITION"], f"{label} target POSITION")
        if nrm is not None and "NORMAL" in tgt:
            nrm += w * g.accessor(tgt["NORMAL"], f"{label} target NORMAL")
        if tan is not None and "TANGENT" in tgt:
            tan[:, :3] += w * g.accessor(tgt["TANGENT"], f"{label} target TANGENT")[:, :3]
    if joint_mats is not None:
        nv = pos.shape[0]
        blend = np.zeros((nv, 4, 4))
        sets = 0
        while f"JOINTS_{sets}" in attrs:
            if f"WEIGHTS_{sets}" not in attrs:
                raise InputError(f"{label}: JOINTS_{sets} without WEIGHTS_{sets}")
            j = g.raw_accessor(attrs[f"JOINTS_{sets}"]).astype(np.int64)
            w = g.accessor(attrs[f"WEIGHTS_{sets}"], f"{label} WEIGHTS_{sets}")
            if j.shape != (nv, 4) or w.shape != (nv, 4):
                raise InputError(f"{label}: JOINTS_{sets} / WEIGHTS_{sets} are not VEC4 per vertex")
            used = w != 0.0
            if np.any(used & ((j < 0) | (j >= len(joint_mats)))):
                bad = int(j[used & ((j < 0) | (j >= len(joint_mats)))].max())
                raise InputError(f"{label}: JOINTS_{sets} names joint {bad} of the skin's {len(joint_mats)}")
            jc = np.clip(j, 0, len(joint_mats) - 1)
            blend += np.einsum("vk,vkab->vab", w, joint_mats[jc])
            sets += 1
        if sets == 0:
            raise InputError(f"{label}: a skinned mesh without JOINTS_0 / WEIGHTS_0")
        pos = np.einsum("vab,vb->va", blend[:, :3, :3], pos) + blend[:, :3, 3]
        if nrm is not None:
            # The inverse transpose per vertex, as the cofactor matrix times sign(det): equal up to a
            # positive scale (renormalised below), and defined for a singular blend (a joint scaled to 0).
            m = blend[:, :3, :3]
            cof = np.stack([np.cross(m[:, :, 1], m[:, :, 2]), np.cross(m[:, :, 2], m[:, :, 0]),
                            np.cross(m[:, :, 0], m[:, :, 1])], axis=2)
            det = np.linalg.det(m)
            nrm = np.einsum("vab,vb->va", cof, nrm) * np.where(det < 0, -1.0, 1.0)[:, None]
        if tan is not None:
            tan[:, :3] = np.einsum("vab,vb->va", blend[:, :3, :3], tan[:, :3])
    if nrm is not None:
        nrm = normalise_rows(nrm)
    if tan is not None:
        tan[:, :3] = normalise_rows(tan[:, :3])
    return pos, nrm, tan


def normalise_rows(v):
    ln = np.linalg.norm(v, axis=1, keepdims=True)
    fallback = np.zeros_like(v)
    fallback[:, 2] = 1.0
    return np.where(ln > 1e-30, v / np.where(ln > 1e-30, ln, 1.0), fallback)


class Pose:
    def __init__(self, g, selection, t):
        self.g = g
        doc = g.doc
        self.posed = evaluate_animations(g, selection, t)
        local, self.trs = local_matrices(doc, self.posed)
        self.world = world_matrices(doc, local)
        self.joint_mats = {}
        nodes = doc.get("nodes", [])
        for si, skin in enumerate(doc.get("skins", [])):
            joints = skin.get("joints", [])
            if not joints:
                raise InputError(f"skin {si} has no joints")
            for j in joints:
                if not isinstance(j, int) or not 0 <= j < len(nodes):
                    raise InputError(f"skin {si} names joint node {j} of {len(nodes)}")
            if "inverseBindMatrices" in skin:
                ibm = g.accessor(skin["inverseBindMatrices"], f"skin {si} inverseBindMatrices")
                if ibm.shape != (len(joints), 16):
                    raise InputError(f"skin {si}: {ibm.shape[0]} inverse bind matrices for {len(joints)} joints")
                ibm = ibm.reshape(-1, 4, 4).transpose(0, 2, 1)
            else:
                ibm = np.repeat(np.eye(4)[None], len(joints), axis=0)
            self.joint_mats[si] = np.stack([self.world[j] @ ibm[k] for k, j in enumerate(joints)])
        for ni, n in enumerate(nodes):
            if "skin" in n and n["skin"] not in self.joint_mats:
                raise InputError(f"node {ni} names skin {n['skin']} of {len(self.joint_mats)}")

    def deformed(self, ni):
        """[(pos, nrm, tan)] per primitive of node ni's mesh, or None when it is rigid."""
        doc = self.g.doc
        node = doc["nodes"][ni]
        mesh = doc["meshes"][node["mesh"]]
        skinned = "skin" in node
        if not skinned and target_count(doc, node) == 0:
            return None
        weights = morph_weights(doc, ni, self.posed)
        out = []
        for pi, prim in enumerate(mesh["primitives"]):
            label = f"node {ni} mesh {node['mesh']} primitive {pi}" + (f" (skin {node['skin']})" if skinned else "")
            w = weights if prim.get("targets") else []
            out.append(deform_primitive(self.g, prim, w, self.joint_mats[node["skin"]] if skinned else None, label))
        return out


# ------------------------------------------------------------------------------------------------
# Writing


class BufferBuilder:
    def __init__(self):
        self.data = bytearray()
        self.views = []
        self.accessors = []

    def view(self, blob, target=None):
        self.data += b"\0" * (-len(self.data) % 4)
        v = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(blob)}
        if target:
            v["target"] = target
        self.data += blob
        self.views.append(v)
        return v

    def float_accessor(self, arr, type_, minmax=False):
        arr = np.ascontiguousarray(arr, dtype="<f4")
        self.view(arr.tobytes(), 34962)
        a = {"bufferView": None, "componentType": 5126, "count": int(arr.shape[0]), "type": type_}
        if minmax and arr.shape[0]:
            a["min"] = [float(x) for x in arr.min(axis=0)]
            a["max"] = [float(x) for x in arr.max(axis=0)]
        self.accessors.append(a)
        return a


def posed_document(g, pose, out_path):
    """The static glTF: every original buffer copied into one, baked attributes appended."""
    src = g.doc
    doc = json.loads(json.dumps(src))
    out_dir = os.path.dirname(os.path.abspath(out_path))
    bb = BufferBuilder()
    # The original buffers, whole, so that every kept bufferView (indices, UVs, images) stays valid.
    shift = []
    for blob, b in zip(g.buffers, src.get("buffers", [])):
        bb.data += b"\0" * (-len(bb.data) % 16)
        shift.append(len(bb.data))
        bb.data += blob[:b["byteLength"]]
    for v in doc.get("bufferViews", []):
        v["byteOffset"] = v.get("byteOffset", 0) + shift[v["buffer"]]
        v["buffer"] = 0
    n_views0, n_acc0 = len(doc.get("bufferViews", [])), len(doc.get("accessors", []))
    new_meshes = []
    roots_added = []
    nodes = doc.get("nodes", [])
    for ni, node in enumerate(nodes):
        if "mesh" in node:
            baked = pose.deformed(ni)
            if baked is not None:
                mesh = json.loads(json.dumps(src["meshes"][node["mesh"]]))
                mesh.pop("weights", None)
                mesh["name"] = (mesh.get("name") or f"mesh{node['mesh']}") + f"_posed_node{ni}"
                for prim, (pos, nrm, tan) in zip(mesh["primitives"], baked):
                    prim.pop("targets", None)
                    attrs = prim["attributes"]
                    for k in [k for k in attrs if k.startswith("JOINTS_") or k.startswith("WEIGHTS_")]:
                        del attrs[k]
                    attrs["POSITION"] = bb.float_accessor(pos, "VEC3", minmax=True)
                    if nrm is not None:
                        attrs["NORMAL"] = bb.float_accessor(nrm, "VEC3")
                    if tan is not None:
                        attrs["TANGENT"] = bb.float_accessor(tan, "VEC4")
                new_meshes.append(mesh)
                mesh_index = len(doc["meshes"]) + len(new_meshes) - 1
                if "skin" in node:
                    # Skinned vertices are in world space (3.7.3): an identity node at the root.
                    roots_added.append({"name": (node.get("name") or f"node{ni}") + "_skinned", "mesh": mesh_index})
                    del node["mesh"]
                else:
                    node["mesh"] = mesh_index
        node.pop("skin", None)
        node.pop("weights", None)
        if pose.trs[ni] is not None and any((ni, p) in pose.posed for p in ("translation", "rotation", "scale")):
            t, r, s = pose.trs[ni]
            node["translation"] = [float(x) for x in t]
            node["rotation"] = [float(x) for x in np.asarray(r) / np.linalg.norm(r)]
            node["scale"] = [float(x) for x in s]
    doc.setdefault("meshes", []).extend(new_meshes)
    for m in doc["meshes"]:
        m.pop("weights", None)
        for p in m["primitives"]:
            p.pop("targets", None)
    scene_index = doc.get("scene", 0)
    for extra in roots_added:
        nodes.append(extra)
        doc.setdefault("scenes", [{"nodes": []}])
        doc["scenes"][scene_index].setdefault("nodes", []).append(len(nodes) - 1)
    doc.pop("animations", None)
    doc.pop("skins", None)
    # Wire the new accessors and views.
    doc.setdefault("bufferViews", [])
    doc.setdefault("accessors", [])
    for k, (v, a) in enumerate(zip(bb.views, bb.accessors)):
        doc["bufferViews"].append(v)
        a["bufferView"] = n_views0 + k
        doc["accessors"].append(a)
    index_of = {id(a): n_acc0 + k for k, a in enumerate(bb.accessors)}
    for m in doc["meshes"]:
        for p in m["primitives"]:
            for k, v in list(p["attributes"].items()):
                if isinstance(v, dict):
                    p["attributes"][k] = index_of[id(v)]
    for img in doc.get("images", []):
        uri = img.get("uri")
        if uri and not uri.startswith("data:"):
            target = os.path.join(g.dir, urllib.parse.unquote(uri))
            img["uri"] = urllib.parse.quote(os.path.relpath(target, out_dir).replace(os.sep, "/"))
    doc["buffers"] = [{"byteLength": len(bb.data)}]
    doc.setdefault("asset", {"version": "2.0"})
    doc["asset"]["generator"] = "rfpt tools/gltf_pose.py"
    return doc, bytes(bb.data)


def write_atomically(outputs):
    """Every (path, bytes) written, or none: temporary files renamed into place at the end."""
    temps = []
    try:
        for path, data in outputs:
            tmp = path + ".tmp"
            with open(tmp, "wb") as f:
                f.write(data)
            temps.append((tmp, path))
        for tmp, path in temps:
            os.replace(tmp, path)
    finally:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.remove(tmp)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--time", type=float, default=0.0)
    ap.add_argument("--animation", default="all")
    ap.add_argument("--out", help="the posed static .gltf to write")
    ap.add_argument("--bin", action="store_true", help="write the buffer as OUT.bin next to it (default: a data URI)")
    ap.add_argument("--print-nodes", action="store_true", help="print every node's posed world matrix as JSON")
    args = ap.parse_args(argv)
    if not math.isfinite(args.time):
        print(f"gltf_pose: error: {args.file}: --time must be finite", file=sys.stderr)
        return 2
    if not args.out and not args.print_nodes:
        ap.error("give --out FILE and/or --print-nodes")
    try:
        g = Gltf(args.file)
        pose = Pose(g, args.animation, args.time)
        for ni in range(len(g.doc.get("nodes", []))):
            if "mesh" in g.doc["nodes"][ni]:
                pose.deformed(ni)  # checks every mesh before anything is written
        if args.print_nodes:
            json.dump([{"node": i, "name": g.doc["nodes"][i].get("name", ""),
                        "world": [float(x) for x in w.T.reshape(-1)]} for i, w in enumerate(pose.world)],
                      sys.stdout, indent=1)
            print()
        if args.out:
            doc, blob = posed_document(g, pose, args.out)
            outputs = []
            if args.bin:
                bin_path = os.path.splitext(args.out)[0] + ".bin"
                doc["buffers"][0]["uri"] = urllib.parse.quote(os.path.basename(bin_path))
                outputs.append((bin_path, blob))
            else:
                doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode("ascii")
            outputs.append((args.out, (json.dumps(doc, indent=1) + "\n").encode("utf-8")))
            write_atomically(outputs)
    except OSError as e:
        print(f"gltf_pose: error: {args.out}: cannot write: {e.strerror}", file=sys.stderr)
        return 2
    except InputError as e:
        print(f"gltf_pose: error: {args.file}: {e}", file=sys.stderr)
        return 2
    except (KeyError, TypeError, ValueError, IndexError) as e:
        print(f"gltf_pose: error: {args.file}: malformed glTF ({type(e).__name__}: {e})", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
