#!/usr/bin/env python3
"""Write the scenes of rfpt's scene-complexity suite into a directory.

    python3 tools/make_bench_scenes.py --out build/bench_scenes [--assets DIR]
    build/rfpt_bench --suite build/bench_scenes
    python3 tools/bench_suite_mitsuba.py --suite build/bench_scenes

Generated here (self-authored, deterministic, CC0 like assets/; nothing is committed, the files
are written at bench time so the suite runs on a fresh clone):

  cad.gltf        CAD-like stand-in: 520 instances (9 part meshes) of tessellated cylinders,
                  discs and plates with holes as CAD exporters write them: cylinder sides one quad
                  per segment over the whole length, caps and plates as fans from a rim vertex
                  (long thin triangles); a floor, one quad light.  ~120k triangles.
  instances.gltf  1296 instances of one 320-triangle mesh (icosphere) on a floor, one quad light.
  interior.gltf   Sponza-class stand-in: a two-storey arcade (40 columns with 48x40 well-shaped
                  triangles each), textured floor and walls (sRGB checker / stripes), hanging
                  cloth, 12 bushes of alpha-masked leaf quads (MASK, binary alpha, NEAREST), open
                  roof under one large quad light.  ~250k triangles.

Wrapped from --assets (or $RFPT_EXT_ASSETS) when present, never copied (the output's buffer and
image URIs point at the asset's own files, relative to --out):

  engine.gltf     2CylinderEngine/glTF/2CylinderEngine.gltf (no licence: local use only) with its
                  node hierarchy, every material made Lambertian (KHR_materials_specular 0, so rfpt
                  and Mitsuba render the same BSDF), one quad light above it, a suite camera.
  sponza.gltf     Sponza/glTF/Sponza.gltf likewise (textured, MASK foliage), quad light through
                  the open roof, a suite camera along the nave.

Every scene has exactly one camera node and is lit only by its quad light (one-sided, facing
down).  A scene whose asset is absent is reported and not written.
"""

import argparse
import json
import math
import os
import struct
import sys
import zlib

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_assets as ma  # noqa: E402  (GltfBuilder, geometry functions, PNG writer)


# ---------------------------------------------------------------------------
# builder writing an external .bin (scenes of 10+ MB)
# ---------------------------------------------------------------------------
class BinBuilder(ma.GltfBuilder):
    def __init__(self, generator):
        super().__init__()
        self.doc["asset"]["generator"] = "rfpt tools/make_bench_scenes.py " + generator
        self.doc["extensionsUsed"] = ["KHR_materials_specular", "KHR_materials_emissive_strength"]

    def mesh_parts(self, name, prims):
        """prims: list of ((pos, nrm, idx, uv or None), material)."""
        out = []
        for (pos, nrm, idx, uv), mat in prims:
            attrs, ind = self.geometry(pos, nrm, idx, ma.UNSIGNED_INT, uv)
            out.append({"attributes": attrs, "indices": ind, "material": mat, "mode": ma.TRIANGLES})
        self.doc["meshes"].append({"name": name, "primitives": out})
        return len(self.doc["meshes"]) - 1

    def texture_png_file(self, name, png, out_dir, mag=ma.NEAREST, min_=ma.NEAREST):
        fn = name + ".png"
        with open(os.path.join(out_dir, fn), "wb") as f:
            f.write(png)
        for k in ("images", "samplers", "textures"):
            self.doc.setdefault(k, [])
        self.doc["images"].append({"name": name, "uri": fn})
        self.doc["samplers"].append({"magFilter": mag, "minFilter": min_, "wrapS": ma.REPEAT, "wrapT": ma.REPEAT})
        self.doc["textures"].append({"name": name, "sampler": len(self.doc["samplers"]) - 1,
                                     "source": len(self.doc["images"]) - 1})
        return len(self.doc["textures"]) - 1

    def write(self, children, out_dir, name):
        root = self.node(name="root", children=children)
        self.doc["scenes"].append({"name": "scene", "nodes": [root]})
        while len(self.blob) % 4:
            self.blob.append(0)
        self.doc["buffers"].append({"byteLength": len(self.blob), "uri": name + ".bin"})
        for k in ("cameras", "materials", "meshes"):
            if not self.doc[k]:
                del self.doc[k]
        with open(os.path.join(out_dir, name + ".bin"), "wb") as f:
            f.write(bytes(self.blob))
        with open(os.path.join(out_dir, name + ".gltf"), "w") as f:
            json.dump(self.doc, f, indent=1)
        ntri = 0
        for n in self.doc["nodes"]:
            if "mesh" in n:
                for p in self.doc["meshes"][n["mesh"]]["primitives"]:
                    ntri += self.doc["accessors"][p["indices"]]["count"] // 3
        print(f"{name}.gltf: {ntri} triangles, {sum('mesh' in n for n in self.doc['nodes'])} mesh nodes")


def png_rgba8(img):
    img = np.ascontiguousarray(img, dtype=np.uint8)
    h, w, c = img.shape
    assert c == 4
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(h))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def lambert(g, name, rgb, tex=None):
    return g.material(name, rgb, specular=0.0, base_tex=tex)


def light_quad(g, center, half_x, half_z, radiance):
    """One-sided quad light facing -Y."""
    pos, nrm, idx = ma.quad(center, (half_x, 0, 0), (0, 0, half_z))
    mat = g.material("light", (0, 0, 0), emissive_radiance=radiance, specular=0.0)
    return g.node(name="light", mesh=g.mesh_parts("light", [((pos, nrm, idx, None), mat)]))


def camera_node(g, eye, target, yfov_deg):
    cam = g.camera("suite", yfov_deg)
    return g.node(name="camera", camera=cam, translation=[float(x) for x in eye],
                  rotation=ma.quat_look_at(eye, target))


def transform_geom(pos, nrm, m):
    lin = m[:3, :3]
    p = pos @ lin.T + m[:3, 3]
    n = nrm @ np.linalg.inv(lin)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return p, n


def floor(half, y, uv_repeat=None):
    pos, nrm, idx = ma.quad((0, y, 0), (half, 0, 0), (0, 0, -half))
    uv = None if uv_repeat is None else ma.quad_uv() * uv_repeat
    return pos, nrm, idx, uv


# ---------------------------------------------------------------------------
# CAD-like parts
# ---------------------------------------------------------------------------
def cylinder_cad(r, length, seg):
    """Along +z, z in [0, length]. Sides: one quad per segment over the full length (smooth
    normals); caps: a fan from rim vertex 0 (flat normals).  CAD-exporter style."""
    a = np.arange(seg) * 2 * math.pi / seg
    ring = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    n_side = np.stack([np.cos(a), np.sin(a), np.zeros(seg)], axis=1)
    p0 = np.column_stack([ring, np.zeros(seg)])
    p1 = np.column_stack([ring, np.full(seg, length)])
    pos = [p0, p1]
    nrm = [n_side, n_side]
    i = np.arange(seg)
    j = (i + 1) % seg
    side = np.stack([i, j, j + seg, i, j + seg, i + seg], axis=1).reshape(-1)
    idx = [side]
    base = 2 * seg
    # bottom cap (normal -z), top cap (+z), fans from vertex 0
    for z, nz in ((0.0, -1.0), (length, 1.0)):
        pos.append(np.column_stack([ring, np.full(seg, z)]))
        nrm.append(np.tile([0.0, 0.0, nz], (seg, 1)))
        k = np.arange(1, seg - 1)
        if nz > 0:
            fan = np.stack([np.zeros_like(k), k, k + 1], axis=1)
        else:
            fan = np.stack([np.zeros_like(k), k + 1, k], axis=1)
        idx.append(fan.reshape(-1) + base)
        base += seg
    return np.concatenate(pos), np.concatenate(nrm), np.concatenate(idx)


def plate_with_hole(w, h, r, seg):
    """Plate [-w,w]x[-h,h] in z=0 (front +z) with a round hole of radius r, triangulated by
    joining each hole-rim segment to the nearest plate corner (long thin triangles)."""
    a = np.arange(seg) * 2 * math.pi / seg
    rim = np.stack([r * np.cos(a), r * np.sin(a), np.zeros(seg)], axis=1)
    corners = np.array([[w, h, 0], [-w, h, 0], [-w, -h, 0], [w, -h, 0]], dtype=np.float64)
    pos = np.concatenate([rim, corners])
    quadrant = (np.floor(a / (math.pi / 2)).astype(int)) % 4  # rim vertex i -> corner index
    tris = []
    for i in range(seg):
        j = (i + 1) % seg
        c = seg + quadrant[i]
        tris.append((i, c, j) if False else (j, i, c))
        if quadrant[j] != quadrant[i]:
            tris.append((j, c, seg + quadrant[j]))
    idx = np.array(tris, dtype=np.int64)
    p0, p1, p2 = pos[idx[:, 0]], pos[idx[:, 1]], pos[idx[:, 2]]
    flip = np.cross(p1 - p0, p2 - p0)[:, 2] < 0
    idx[flip] = idx[flip][:, ::-1]
    nrm = np.tile([0.0, 0.0, 1.0], (len(pos), 1))
    return pos, nrm, idx.reshape(-1)


def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    x, y, z, w = q
    m = np.eye(4)
    m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return m


def build_cad(out):
    rng = np.random.default_rng(11)
    g = BinBuilder("cad")
    mats = [lambert(g, n, c) for n, c in (("steel", (0.6, 0.6, 0.62)), ("brass", (0.7, 0.5, 0.2)),
                                          ("paint", (0.15, 0.3, 0.6)), ("rubber", (0.08, 0.08, 0.08)))]
    parts = [cylinder_cad(0.02, 1.0, 48), cylinder_cad(0.05, 0.6, 64), cylinder_cad(0.01, 0.8, 32),
             cylinder_cad(0.12, 0.04, 96), cylinder_cad(0.03, 0.3, 40), cylinder_cad(0.2, 0.02, 128),
             plate_with_hole(0.3, 0.2, 0.08, 64), plate_with_hole(0.15, 0.15, 0.1, 96), cylinder_cad(0.006, 1.2, 24)]
    meshes = [g.mesh_parts(f"part{i}", [((p, n, ix, None), mats[i % len(mats)])]) for i, (p, n, ix) in enumerate(parts)]
    children = []
    for k in range(520):
        m = ma.mat_translate(rng.uniform([-0.9, 0.05, -0.9], [0.9, 1.1, 0.9])) @ random_rotation(rng)
        children.append(g.node(name=f"p{k}", mesh=meshes[k % len(meshes)], matrix=ma.gltf_matrix(m)))
    fl = g.mesh_parts("floor", [(floor(2.0, 0.0), lambert(g, "floor", (0.5, 0.5, 0.5)))])
    children.append(g.node(name="floor", mesh=fl))
    children.append(light_quad(g, (0.0, 2.4, 0.0), 0.6, 0.6, (12.0, 12.0, 12.0)))
    children.append(camera_node(g, (2.1, 1.7, 2.5), (0.0, 0.5, 0.0), 40.0))
    g.write(children, out, "cad")


def build_instances(out):
    rng = np.random.default_rng(12)
    g = BinBuilder("instances")
    pos, idx = ma.icosphere(2)  # 320 triangles
    mat = lambert(g, "ball", (0.7, 0.3, 0.25))
    mesh = g.mesh_parts("ball", [((pos, pos.copy(), idx, None), mat)])
    children = []
    n = 36
    for i in range(n):
        for j in range(n):
            s = rng.uniform(0.015, 0.03)
            t = [(i - n / 2 + 0.5) * 0.055 + rng.uniform(-0.01, 0.01), s + rng.uniform(0, 0.3),
                 (j - n / 2 + 0.5) * 0.055 + rng.uniform(-0.01, 0.01)]
            children.append(g.node(name=f"b{i}_{j}", mesh=mesh, translation=[float(x) for x in t],
                                   scale=[float(s)] * 3))
    fl = g.mesh_parts("floor", [(floor(2.0, 0.0), lambert(g, "floor", (0.6, 0.6, 0.6)))])
    children.append(g.node(name="floor", mesh=fl))
    children.append(light_quad(g, (0.0, 1.6, 0.0), 0.5, 0.5, (10.0, 10.0, 10.0)))
    children.append(camera_node(g, (1.4, 0.9, 1.6), (0.0, 0.1, 0.0), 45.0))
    g.write(children, out, "instances")


# ---------------------------------------------------------------------------
# Sponza-class interior
# ---------------------------------------------------------------------------
def column(r, h, seg, rings):
    a = np.arange(seg + 1) * 2 * math.pi / seg
    y = np.linspace(0.0, h, rings + 1)
    A, Y = np.meshgrid(a, y)
    pos = np.stack([r * np.cos(A), Y, r * np.sin(A)], axis=-1).reshape(-1, 3)
    nrm = np.stack([np.cos(A), np.zeros_like(A), np.sin(A)], axis=-1).reshape(-1, 3)
    uv = np.stack([A / (2 * math.pi) * 2, Y / h * 4], axis=-1).reshape(-1, 2)
    i, j = np.meshgrid(np.arange(seg), np.arange(rings))
    v0 = (j * (seg + 1) + i).reshape(-1)
    v1, v2, v3 = v0 + 1, v0 + seg + 1, v0 + seg + 2
    idx = np.stack([v0, v2, v1, v1, v2, v3], axis=1).reshape(-1)
    return pos, nrm, idx, uv


def grid_plane(center, u, v, nu, nv, uv_scale, wave=0.0, rng=None):
    """A subdivided quad c + s u + t v, s,t in [-1,1]; front along cross(u, v); optional wave
    along the normal (cloth)."""
    c, u, v = (np.asarray(x, dtype=np.float64) for x in (center, u, v))
    n = np.cross(u, v)
    n /= np.linalg.norm(n)
    s, t = np.meshgrid(np.linspace(-1, 1, nu + 1), np.linspace(-1, 1, nv + 1))
    off = wave * np.sin(s * 9.0) * (1 - t) * 0.5
    pos = (c + s[..., None] * u + t[..., None] * v + off[..., None] * n).reshape(-1, 3)
    # normals of the waved surface, d(pos)/ds x d(pos)/dt
    dds = u + (wave * 9.0 * np.cos(s * 9.0) * (1 - t) * 0.5)[..., None] * n
    ddt = v + (-wave * np.sin(s * 9.0) * 0.5)[..., None] * n
    nrm = np.cross(dds, ddt).reshape(-1, 3)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    uv = np.stack([(s + 1) * 0.5 * uv_scale[0], (1 - t) * 0.5 * uv_scale[1]], axis=-1).reshape(-1, 2)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv))
    v0 = (j * (nu + 1) + i).reshape(-1)
    v1, v2, v3 = v0 + 1, v0 + nu + 1, v0 + nu + 2
    idx = np.stack([v0, v1, v3, v0, v3, v2], axis=1).reshape(-1)
    return pos, nrm, idx, uv


def checker_rgb(n, sq, a, b):
    y, x = np.mgrid[0:n, 0:n]
    m = ((x // sq + y // sq) % 2 == 0)[..., None]
    return np.where(m, ma.srgb_encode(np.array(a)), ma.srgb_encode(np.array(b))).astype(np.uint8)


def leaf_rgba(n=64):
    y, x = (np.mgrid[0:n, 0:n] + 0.5) / n * 2 - 1
    inside = (x / 0.45) ** 2 + (y / 0.95) ** 2 <= 1.0
    img = np.zeros((n, n, 4), dtype=np.uint8)
    img[..., :3] = ma.srgb_encode(np.array([0.12, 0.35, 0.08]))
    img[..., 1] = np.where(np.abs(x) < 0.05, ma.srgb_encode(np.array([0.3]))[0], img[..., 1])
    img[..., 3] = np.where(inside, 255, 0)
    return img


def build_interior(out):
    rng = np.random.default_rng(13)
    g = BinBuilder("interior")
    tex_floor = g.texture_png_file("interior_floor", ma.png_rgb8(checker_rgb(128, 16, (0.6, 0.55, 0.45), (0.25, 0.22, 0.2))), out)
    tex_wall = g.texture_png_file("interior_wall", ma.png_rgb8(checker_rgb(64, 4, (0.7, 0.65, 0.55), (0.55, 0.5, 0.42))), out)
    tex_cloth = g.texture_png_file("interior_cloth", ma.png_rgb8(checker_rgb(64, 8, (0.6, 0.1, 0.1), (0.5, 0.4, 0.1))), out)
    tex_leaf = g.texture_png_file("interior_leaf", png_rgba8(leaf_rgba()), out)
    m_floor = lambert(g, "floor", (1, 1, 1), tex_floor)
    m_wall = lambert(g, "wall", (1, 1, 1), tex_wall)
    m_col = lambert(g, "column", (0.9, 0.88, 0.8), tex_wall)
    m_cloth = lambert(g, "cloth", (1, 1, 1), tex_cloth)
    m_leaf = lambert(g, "leaf", (1, 1, 1), tex_leaf)
    g.doc["materials"][m_leaf]["alphaMode"] = "MASK"
    g.doc["materials"][m_leaf]["alphaCutoff"] = 0.5
    g.doc["materials"][m_leaf]["doubleSided"] = True
    X, Z, H = 6.0, 2.5, 6.0
    prims = [
        (grid_plane((0, 0, 0), (X, 0, 0), (0, 0, -Z), 24, 10, (12, 5)), m_floor),
        (grid_plane((0, H / 2, -Z), (X, 0, 0), (0, H / 2, 0), 24, 12, (12, 6)), m_wall),
        (grid_plane((0, H / 2, Z), (-X, 0, 0), (0, H / 2, 0), 24, 12, (12, 6)), m_wall),
        (grid_plane((-X, H / 2, 0), (0, 0, -Z), (0, H / 2, 0), 10, 12, (5, 6)), m_wall),
        (grid_plane((X, H / 2, 0), (0, 0, Z), (0, H / 2, 0), 10, 12, (5, 6)), m_wall),
        # gallery floor between the storeys, both sides (front up and down)
        (grid_plane((0, 3.0, -1.9), (X, 0, 0), (0, 0, -0.6), 24, 4, (12, 1)), m_floor),
        (grid_plane((0, 2.999, -1.9), (X, 0, 0), (0, 0, 0.6), 24, 4, (12, 1)), m_wall),
        (grid_plane((0, 3.0, 1.9), (X, 0, 0), (0, 0, -0.6), 24, 4, (12, 1)), m_floor),
        (grid_plane((0, 2.999, 1.9), (X, 0, 0), (0, 0, 0.6), 24, 4, (12, 1)), m_wall),
    ]
    col = column(0.18, 2.9, 48, 40)
    for storey in range(2):
        for side in (-1, 1):
            for k in range(10):
                p = col[0] + np.array([-5.4 + k * 1.2, storey * 3.0, side * 1.3])
                prims.append(((p, col[1], col[2], col[3]), m_col))
    # hanging cloth from the gallery
    for k in range(3):
        prims.append((grid_plane((-3.6 + k * 3.6, 2.2, -1.28 + 0.0), (0.55, 0, 0), (0, 0.75, 0), 100, 66, (2, 3), wave=0.05), m_cloth))
        prims.append((grid_plane((-3.6 + k * 3.6, 2.2, 1.28), (-0.55, 0, 0), (0, 0.75, 0), 100, 66, (2, 3), wave=0.05), m_cloth))
    # bushes of alpha-masked leaves (double-sided quads)
    leaves_p, leaves_n, leaves_i, leaves_uv = [], [], [], []
    base = 0
    for b in range(12):
        c = np.array([-5.0 + (b % 6) * 2.0, 0.0, -0.9 if b < 6 else 0.9])
        for _ in range(1500):
            m = ma.mat_translate(c + rng.uniform([-0.35, 0.05, -0.35], [0.35, 0.9, 0.35])) @ random_rotation(rng)
            pos, nrm, idx = ma.quad((0, 0, 0), (0.03, 0, 0), (0, 0.06, 0))
            p, n = transform_geom(pos, nrm, m)
            leaves_p.append(p)
            leaves_n.append(n)
            leaves_i.append(idx + base)
            leaves_uv.append(ma.quad_uv())
            base += 4
    prims.append(((np.concatenate(leaves_p), np.concatenate(leaves_n), np.concatenate(leaves_i), np.concatenate(leaves_uv)), m_leaf))
    # one mesh per kind of surface, as an exporter would write it
    by_mat = {}
    for (p, n, i, uv), m in prims:
        by_mat.setdefault(m, []).append((p, n, i, uv))
    children = []
    for m, parts in by_mat.items():
        pos, nrm, idx, uv, off = [], [], [], [], 0
        for p, n, i, t in parts:
            pos.append(p)
            nrm.append(n)
            idx.append(i + off)
            uv.append(t)
            off += len(p)
        geom = (np.concatenate(pos), np.concatenate(nrm), np.concatenate(idx), np.concatenate(uv))
        name = g.doc["materials"][m]["name"]
        children.append(g.node(name=name, mesh=g.mesh_parts(name, [(geom, m)])))
    children.append(light_quad(g, (0.0, H + 1.0, 0.0), 4.0, 1.6, (6.0, 5.8, 5.2)))
    children.append(camera_node(g, (-5.3, 1.6, 0.3), (2.0, 2.2, -0.2), 60.0))
    g.write(children, out, "interior")


# ---------------------------------------------------------------------------
# wrappers of external assets
# ---------------------------------------------------------------------------
def world_bounds(doc):
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)

    def local(node):
        if "matrix" in node:
            return np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T
        t = ma.mat_translate(node.get("translation", [0, 0, 0]))
        x, y, z, w = node.get("rotation", [0, 0, 0, 1])
        r = np.eye(4)
        r[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
        return t @ r @ ma.mat_scale(node.get("scale", [1, 1, 1]))

    def walk(ni, parent):
        nonlocal lo, hi
        node = doc["nodes"][ni]
        w = parent @ local(node)
        if "mesh" in node:
            for p in doc["meshes"][node["mesh"]]["primitives"]:
                acc = doc["accessors"][p["attributes"]["POSITION"]]
                a, b = np.asarray(acc["min"]), np.asarray(acc["max"])
                corners = np.array([[x, y, z, 1] for x in (a[0], b[0]) for y in (a[1], b[1]) for z in (a[2], b[2])])
                cw = corners @ w.T
                lo = np.minimum(lo, cw[:, :3].min(axis=0))
                hi = np.maximum(hi, cw[:, :3].max(axis=0))
        for c in node.get("children", []):
            walk(c, w)
    for r in doc["scenes"][doc.get("scene", 0)]["nodes"]:
        walk(r, np.eye(4))
    return lo, hi


def wrap_asset(src, out, name, place):
    """Copies src's JSON into out/name.gltf with URIs pointing at src's files, Lambertian
    materials, no file camera, and a light and camera from place(lo, hi) -> (light center,
    half_x, half_z, radiance, eye, target, yfov_deg)."""
    with open(src, encoding="utf-8") as f:
        doc = json.load(f)
    src_dir = os.path.dirname(os.path.abspath(src))
    rel = os.path.relpath(src_dir, os.path.abspath(out))
    for b in doc.get("buffers", []):
        if not b["uri"].startswith("data:"):
            b["uri"] = rel + "/" + b["uri"]
    for im in doc.get("images", []):
        if "uri" in im and not im["uri"].startswith("data:"):
            im["uri"] = rel + "/" + im["uri"]
    for n in doc["nodes"]:
        n.pop("camera", None)
    doc.pop("cameras", None)
    for m in doc.get("materials", []):
        pbr = m.setdefault("pbrMetallicRoughness", {})
        pbr["metallicFactor"] = 0.0
        pbr.pop("metallicRoughnessTexture", None)
        m.setdefault("extensions", {})["KHR_materials_specular"] = {"specularFactor": 0.0}
    used = doc.setdefault("extensionsUsed", [])
    for e in ("KHR_materials_specular", "KHR_materials_emissive_strength"):
        if e not in used:
            used.append(e)
    lo, hi = world_bounds(doc)
    center, hx, hz, rad, eye, target, yfov = place(lo, hi)
    # the light and the camera, in a second (embedded) buffer
    g = ma.GltfBuilder()
    pos, nrm, idx = ma.quad(center, (hx, 0, 0), (0, 0, hz))
    attrs, ind = g.geometry(pos, nrm, idx, ma.UNSIGNED_INT)
    blob = g.finish([])["buffers"][0]
    nb = len(doc.setdefault("buffers", []))
    nv = len(doc.setdefault("bufferViews", []))
    na = len(doc.setdefault("accessors", []))
    doc["buffers"].append(blob)
    for v in g.doc["bufferViews"]:
        doc["bufferViews"].append(dict(v, buffer=nb))
    for a in g.doc["accessors"]:
        doc["accessors"].append(dict(a, bufferView=a["bufferView"] + nv))
    mat = {"name": "suite_light", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0.0},
           "emissiveFactor": [c / max(rad) for c in rad],
           "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": max(rad)},
                          "KHR_materials_specular": {"specularFactor": 0.0}}}
    doc.setdefault("materials", []).append(mat)
    doc.setdefault("meshes", []).append({"name": "suite_light", "primitives": [
        {"attributes": {k: v + na for k, v in attrs.items()}, "indices": ind + na,
         "material": len(doc["materials"]) - 1, "mode": 4}]})
    doc["nodes"].append({"name": "suite_light", "mesh": len(doc["meshes"]) - 1})
    doc["cameras"] = [{"name": "suite", "type": "perspective", "perspective": {"yfov": math.radians(yfov), "znear": 0.01}}]
    doc["nodes"].append({"name": "suite_camera", "camera": 0, "translation": [float(x) for x in eye],
                         "rotation": ma.quat_look_at(eye, target)})
    scene = doc["scenes"][doc.get("scene", 0)]
    scene["nodes"] = list(scene["nodes"]) + [len(doc["nodes"]) - 2, len(doc["nodes"]) - 1]
    with open(os.path.join(out, name + ".gltf"), "w") as f:
        json.dump(doc, f)
    print(f"{name}.gltf: wraps {src} (bounds {np.round(lo, 3).tolist()} .. {np.round(hi, 3).tolist()})")


def engine_place(lo, hi):
    c = (lo + hi) / 2
    ext = hi - lo
    d = float(np.linalg.norm(ext))
    light = (c[0], hi[1] + 0.6 * ext[1], c[2])
    eye = c + np.array([0.6, 0.5, 0.85]) * d
    return light, 0.35 * ext[0], 0.35 * ext[2], (10.0, 10.0, 10.0), eye, c, 45.0


def sponza_place(lo, hi):
    c = (lo + hi) / 2
    ext = hi - lo
    light = (c[0], hi[1] + 0.05 * ext[1], c[2])
    eye = np.array([lo[0] + 0.1 * ext[0], lo[1] + 0.12 * ext[1], c[2]])
    target = np.array([hi[0], lo[1] + 0.3 * ext[1], c[2]])
    return light, 0.3 * ext[0], 0.15 * ext[2], (8.0, 8.0, 8.0), eye, target, 60.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="build/bench_scenes")
    ap.add_argument("--assets", default=os.environ.get("RFPT_EXT_ASSETS", ""),
                    help="directory with 2CylinderEngine/glTF/ and Sponza/glTF/ (default $RFPT_EXT_ASSETS)")
    ap.add_argument("--only", default="", help="comma list of scenes to write")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    only = set(a.only.split(",")) if a.only else None
    want = lambda n: only is None or n in only  # noqa: E731
    if want("cad"):
        build_cad(a.out)
    if want("instances"):
        build_instances(a.out)
    if want("interior"):
        build_interior(a.out)
    for name, rel, place in (("engine", "2CylinderEngine/glTF/2CylinderEngine.gltf", engine_place),
                             ("sponza", "Sponza/glTF/Sponza.gltf", sponza_place)):
        if not want(name):
            continue
        src = os.path.join(a.assets, rel) if a.assets else ""
        ok = bool(src) and os.path.isfile(src)
        if ok:
            with open(src, encoding="utf-8") as f:
                d = json.load(f)
            missing = [b["uri"] for b in d.get("buffers", []) + d.get("images", [])
                       if "uri" in b and not b["uri"].startswith("data:")
                       and not os.path.isfile(os.path.join(os.path.dirname(src), b["uri"]))]
            if missing:
                print(f"{name}: ABSENT: {src} lacks {', '.join(missing[:3])}{' ...' if len(missing) > 3 else ''}")
                ok = False
        elif a.assets:
            print(f"{name}: ABSENT: {src} not found")
        else:
            print(f"{name}: ABSENT: no --assets / RFPT_EXT_ASSETS given")
        target = os.path.join(a.out, name + ".gltf")
        if ok:
            wrap_asset(src, a.out, name, place)
        elif os.path.exists(target):
            os.remove(target)


if __name__ == "__main__":
    main()
