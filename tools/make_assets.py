#!/usr/bin/env python3
"""Write the self-authored glTF 2.0 test scenes of rfpt into assets/.

Only the Python standard library and numpy are used.  Every scene is a
single .gltf file with one base64 data-URI buffer (little-endian); textures
are PNG images embedded as data URIs (written with zlib + struct).

  assets/cornell.gltf     Cornell box in the convention of Mitsuba 3's
                          mi.cornell_box() (numbers copied from Mitsuba 3.x,
                          see assets/README.md)
  assets/furnace.gltf     white-furnace test: albedo-0.5 Lambertian icosphere
                          inside an inward-facing emitter of radiance 1
  assets/checker.gltf     closed white room, checkerboard-textured floor, lit
                          indirectly by an up-facing light (texture detail)
  assets/glossy.gltf      Cornell box with a GGX metal box, a glossy
                          dielectric box and a glossy dielectric floor
  assets/thin_shelf.gltf  Cornell box (no boxes) with a 0.02-thick plate
                          0.08 above the floor (thin-wall light leaks)
  assets/dof.gltf         depth of field: checker floor receding from the
                          camera, boxes at near, focus and far depths

Usage:  python3 tools/make_assets.py [--out-dir assets] [--only NAME.gltf,...]

Conventions (glTF 2.0): right-handed, +y up, cameras look along their local
-z axis, counter-clockwise (CCW) winding is the front face.  All materials are
purely Lambertian: metallicFactor 0, roughnessFactor 1 and
KHR_materials_specular.specularFactor 0, except the glossy materials of
glossy.gltf (see assets/README.md).  Emission radiance is
emissiveFactor * KHR_materials_emissive_strength.emissiveStrength.
"""

import argparse
import base64
import json
import math
import os
import struct
import zlib

import numpy as np

# glTF constants
FLOAT = 5126
UNSIGNED_SHORT = 5123
UNSIGNED_INT = 5125
ARRAY_BUFFER = 34962
ELEMENT_ARRAY_BUFFER = 34963
TRIANGLES = 4
NEAREST = 9728
LINEAR = 9729
REPEAT = 10497

EXTENSIONS = ["KHR_materials_specular", "KHR_materials_emissive_strength"]

# ---------------------------------------------------------------------------
# Numbers copied from the Python function mitsuba.cornell_box() of Mitsuba 3
# (checked against mitsuba 3.9.1 from PyPI).
# ---------------------------------------------------------------------------
CORNELL_WHITE = (0.885809, 0.698859, 0.666422)
CORNELL_RED = (0.570068, 0.0430135, 0.0443706)
CORNELL_GREEN = (0.105421, 0.37798, 0.076425)
CORNELL_LIGHT_RADIANCE = (18.387, 13.9873, 6.75357)
CORNELL_CAMERA_POS = (0.0, 0.0, 3.9)
# mi.cornell_box() uses fov 39.3077 deg with fov_axis 'smaller'; for the square
# images used here that is the full vertical field of view = glTF yfov.
# (A yfov of 19.5 deg -- roughly the HALF angle -- would show neither side
# wall nor the light, so the full angle is used.)
CORNELL_YFOV_DEG = 39.3077
CORNELL_LIGHT_HALF = 0.23      # square light, half-size 0.23 (Mitsuba: 0.23 x 0.19)
CORNELL_LIGHT_CENTER = (0.0, 0.99, 0.01)

FURNACE_CAMERA_POS = (0.0, 0.0, 4.0)
FURNACE_YFOV_DEG = 40.0
FURNACE_ENCLOSURE_HALF = 5.0
FURNACE_ALBEDO = 0.5
ICOSPHERE_LEVEL = 3

# checker.gltf: closed room [-1,1]^3, checkerboard floor, up-facing light
CHECKER_TEX_SIZE = 256            # texels per side
CHECKER_SQUARES = 16              # squares per side -> 16 texels per square
CHECKER_BRIGHT = 0.8              # linear albedo of the bright squares
CHECKER_DARK = 0.1                # linear albedo of the dark squares
CHECKER_WALL = 0.8                # walls and ceiling
CHECKER_LIGHT_CENTER = (0.0, 0.6, 0.0)
CHECKER_LIGHT_HALF = 0.2
CHECKER_LIGHT_STRENGTH = 20.0     # emissiveFactor (1,1,1) x 20
CHECKER_CAMERA_TARGET = (0.0, -0.9, 0.0)
# The brief asked for (0, 0.6, 2.4), which is outside the closed room (the
# shader shades back faces, so it would see the unlit outside of the front
# wall).  The camera is moved along the same line of sight into the room:
# (0,-0.9,0) + 0.4 * (0, 1.5, 2.4) = (0, -0.3, 0.96).
CHECKER_CAMERA_POS = (0.0, -0.3, 0.96)
CHECKER_YFOV_DEG = 50.0

# glossy.gltf: Cornell box, glossy materials (GGX)
GLOSSY_TALL = dict(base=(0.9, 0.9, 0.9), metallic=1.0, roughness=0.25, specular=None)
GLOSSY_SHORT = dict(base=(0.2, 0.4, 0.8), metallic=0.0, roughness=0.15, specular=1.0)
GLOSSY_FLOOR = dict(base=(0.7, 0.7, 0.7), metallic=0.0, roughness=0.35, specular=1.0)

# thin_shelf.gltf: closed plate, outward faces
SHELF_MIN = (-0.6, -0.92, -0.6)
SHELF_MAX = (0.6, -0.90, 0.3)
SHELF_ALBEDO = 0.8


# ---------------------------------------------------------------------------
# small math functions
# ---------------------------------------------------------------------------
def quat_axis_angle(axis, deg):
    """Unit quaternion [x, y, z, w] (glTF order) for a right-handed rotation."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    h = math.radians(deg) * 0.5
    s = math.sin(h)
    return [_clean(a[0] * s), _clean(a[1] * s), _clean(a[2] * s), _clean(math.cos(h))]


def _clean(v):
    """Snap round-off (|v| < 1e-12, incl. -0.0) to 0.0 for tidy JSON."""
    return 0.0 if abs(v) < 1e-12 else float(v)


def mat_translate(t):
    m = np.eye(4)
    m[:3, 3] = t
    return m


def mat_scale(s):
    return np.diag([s[0], s[1], s[2], 1.0])


def mat_rotate(axis, deg):
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    x, y, z = a
    r = np.array([
        [c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
        [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
        [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)],
    ])
    m = np.eye(4)
    m[:3, :3] = r
    return m


def quat_look_at(eye, target, up=(0.0, 1.0, 0.0)):
    """Quaternion [x, y, z, w] turning the camera's -z axis towards target,
    keeping its +y axis in the plane of `up` (glTF camera convention)."""
    f = np.asarray(target, dtype=np.float64) - np.asarray(eye, dtype=np.float64)
    f /= np.linalg.norm(f)
    r = np.cross(f, np.asarray(up, dtype=np.float64))
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    m = np.column_stack([r, u, -f])          # columns: local x, y, z in world
    tr = np.trace(m)
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2.0
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k]) * 2.0
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    q = np.asarray(q) / np.linalg.norm(q)
    return [_clean(v) for v in q]


def quat_rotate(q, v):
    """Rotate vector v by unit quaternion q = [x, y, z, w]."""
    x, y, z, w = q
    qv = np.array([x, y, z])
    v = np.asarray(v, dtype=np.float64)
    t = 2.0 * np.cross(qv, v)
    return v + w * t + np.cross(qv, t)


def gltf_matrix(m):
    """4x4 numpy matrix -> glTF column-major list of 16 floats."""
    return [_clean(v) for v in np.asarray(m, dtype=np.float64).T.reshape(-1)]


# ---------------------------------------------------------------------------
# geometry
# ---------------------------------------------------------------------------
def quad(center, u, v):
    """Quad c +- u +- v; front (CCW) side faces along cross(u, v)."""
    c, u, v = (np.asarray(x, dtype=np.float64) for x in (center, u, v))
    n = np.cross(u, v)
    n /= np.linalg.norm(n)
    pos = np.array([c - u - v, c + u - v, c + u + v, c - u + v])
    nrm = np.tile(n, (4, 1))
    idx = np.array([0, 1, 2, 0, 2, 3])
    return pos, nrm, idx


def box(lo, hi):
    """Closed axis-aligned box [lo, hi], 24 vertices, outward CCW, flat normals."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    c, h = (lo + hi) * 0.5, (hi - lo) * 0.5
    faces = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            a = np.zeros(3)
            a[(axis + 1) % 3] = h[(axis + 1) % 3]
            b = np.zeros(3)
            b[(axis + 2) % 3] = h[(axis + 2) % 3] * sign   # cross(a, b) = sign*axis
            fc = c.copy()
            fc[axis] += sign * h[axis]
            faces.append(quad(fc, a, b))
    return merge(faces)


def quad_uv():
    """TEXCOORD_0 for the vertices of quad()/unit_quad(): u = 0..1 along +u,
    v = 0..1 along -v (glTF v runs down the image)."""
    return np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])


def merge(parts):
    pos, nrm, idx, base = [], [], [], 0
    for p, n, i in parts:
        pos.append(p)
        nrm.append(n)
        idx.append(i + base)
        base += len(p)
    return np.concatenate(pos), np.concatenate(nrm), np.concatenate(idx)


def unit_quad():
    """[-1,1]^2 in the z=0 plane, front face +z."""
    return quad((0, 0, 0), (1, 0, 0), (0, 1, 0))


def cube(half=1.0, inward=False):
    """Axis-aligned cube [-h,h]^3, 24 vertices, flat normals."""
    h = float(half)
    faces = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            n = np.zeros(3)
            n[axis] = sign
            a = np.zeros(3)
            a[(axis + 1) % 3] = h
            b = np.zeros(3)
            b[(axis + 2) % 3] = h
            # cross(a, b) is +axis; flip b so that cross points along the
            # wanted front direction (outward: sign*axis, inward: -sign*axis)
            front = -sign if inward else sign
            if front < 0:
                b = -b
            faces.append(quad(n * h, a, b))
    return merge(faces)


def icosphere(level):
    t = (1.0 + math.sqrt(5.0)) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0),
             (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
             (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    verts = [np.array(v, dtype=np.float64) / np.linalg.norm(v) for v in verts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
             (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
             (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
             (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        cache = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]

        nf = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = nf
    pos = np.array(verts)
    idx = np.array(faces, dtype=np.int64)
    # enforce outward CCW winding
    p0, p1, p2 = pos[idx[:, 0]], pos[idx[:, 1]], pos[idx[:, 2]]
    outward = np.einsum("ij,ij->i", np.cross(p1 - p0, p2 - p0), p0 + p1 + p2) > 0
    idx[~outward] = idx[~outward][:, ::-1]
    return pos, idx.reshape(-1)


# ---------------------------------------------------------------------------
# images
# ---------------------------------------------------------------------------
def srgb_encode(lin):
    """Linear [0,1] -> 8-bit sRGB (IEC 61966-2-1 transfer function)."""
    lin = np.clip(np.asarray(lin, dtype=np.float64), 0.0, 1.0)
    s = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1.0 / 2.4) - 0.055)
    return np.round(s * 255.0).astype(np.uint8)


def srgb_decode(b):
    s = np.asarray(b, dtype=np.float64) / 255.0
    return np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)


def png_rgb8(img):
    """Encode an (H, W, 3) uint8 array as a PNG (8-bit RGB, filter 0, no
    gamma/sRGB chunks: baseColor textures are sRGB by the glTF spec)."""
    img = np.ascontiguousarray(img, dtype=np.uint8)
    h, w, c = img.shape
    assert c == 3
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(h))

    def chunk(tag, data):
        return (struct.pack(">I", len(data)) + tag + data
                + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n"
            + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 9))
            + chunk(b"IEND", b""))


def png_decode_rgb8(data):
    """Minimal decoder for what png_rgb8 writes (used by the self-check)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, hdr = 8, b"", None
    while pos < len(data):
        n, = struct.unpack(">I", data[pos:pos + 4])
        tag, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        crc, = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])
        assert crc == zlib.crc32(tag + body) & 0xFFFFFFFF, tag
        if tag == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif tag == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, ctype, _, _, interlace = hdr
    assert depth == 8 and ctype == 2 and interlace == 0
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + 3 * w)
    assert np.all(raw[:, 0] == 0), "only filter type 0 is written"
    return raw[:, 1:].reshape(h, w, 3)


def checker_image():
    """CHECKER_TEX_SIZE^2 texels, CHECKER_SQUARES^2 squares; texel (row j,
    column i) is bright where (i // s + j // s) is even, s = texels/square."""
    n, s = CHECKER_TEX_SIZE, CHECKER_TEX_SIZE // CHECKER_SQUARES
    i = np.arange(n) // s
    bright = ((i[None, :] + i[:, None]) % 2) == 0
    lin = np.where(bright, CHECKER_BRIGHT, CHECKER_DARK)
    return np.repeat(srgb_encode(lin)[:, :, None], 3, axis=2)


# ---------------------------------------------------------------------------
# glTF writer
# ---------------------------------------------------------------------------
class GltfBuilder:
    def __init__(self):
        self.blob = bytearray()
        self.doc = {
            "asset": {"version": "2.0", "generator": "rfpt tools/make_assets.py",
                      "copyright": "CC0-1.0 (self-authored test asset)"},
            "extensionsUsed": list(EXTENSIONS),
            "scene": 0,
            "scenes": [],
            "nodes": [],
            "meshes": [],
            "materials": [],
            "cameras": [],
            "accessors": [],
            "bufferViews": [],
            "buffers": [],
        }

    def use_extension(self, name):
        """Adds NAME to extensionsUsed (never to extensionsRequired: every scene
        still loads, without the feature, in a loader that lacks it)."""
        if name not in self.doc["extensionsUsed"]:
            self.doc["extensionsUsed"].append(name)

    def light(self, name, kind, color, intensity, inner=None, outer=None):
        """KHR_lights_punctual light; returns its index.  kind: point, spot,
        directional; inner/outer: spot cone angles in radians."""
        self.use_extension("KHR_lights_punctual")
        ext = self.doc.setdefault("extensions", {}).setdefault("KHR_lights_punctual",
                                                               {"lights": []})
        lt = {"name": name, "type": kind, "color": [float(c) for c in color],
              "intensity": float(intensity)}
        if kind == "spot":
            lt["spot"] = {"innerConeAngle": float(inner), "outerConeAngle": float(outer)}
        ext["lights"].append(lt)
        return len(ext["lights"]) - 1

    def _view(self, data, target):
        while len(self.blob) % 4:
            self.blob.append(0)
        off = len(self.blob)
        self.blob += data
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": off,
                                        "byteLength": len(data), "target": target})
        return len(self.doc["bufferViews"]) - 1

    def _accessor(self, acc):
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def vec3(self, arr, with_minmax, type_="VEC3"):
        a = np.ascontiguousarray(arr, dtype="<f4")
        view = self._view(a.tobytes(), ARRAY_BUFFER)
        acc = {"bufferView": view, "componentType": FLOAT, "count": int(a.shape[0]),
               "type": type_}
        if with_minmax:
            acc["min"] = [float(x) for x in a.min(axis=0)]
            acc["max"] = [float(x) for x in a.max(axis=0)]
        return self._accessor(acc)

    def indices(self, idx, ctype):
        dt = "<u2" if ctype == UNSIGNED_SHORT else "<u4"
        a = np.ascontiguousarray(idx, dtype=dt)
        view = self._view(a.tobytes(), ELEMENT_ARRAY_BUFFER)
        return self._accessor({"bufferView": view, "componentType": ctype,
                               "count": int(a.shape[0]), "type": "SCALAR",
                               "min": [int(a.min())], "max": [int(a.max())]})

    def geometry(self, pos, nrm, idx, ctype, uv=None):
        """Returns primitive attribute dict + indices accessor (shareable)."""
        attrs = {"POSITION": self.vec3(pos, True)}
        if nrm is not None:
            attrs["NORMAL"] = self.vec3(nrm, False)
        if uv is not None:
            attrs["TEXCOORD_0"] = self.vec3(uv, True, "VEC2")
        return attrs, self.indices(idx, ctype)

    def texture_png(self, name, png, mag=NEAREST, min_=NEAREST, wrap=REPEAT):
        """Embed a PNG as a data-URI image; returns the texture index.
        (images/samplers/textures only appear in files that use them.)"""
        for k in ("images", "samplers", "textures"):
            self.doc.setdefault(k, [])
        self.doc["images"].append({"name": name, "mimeType": "image/png",
                                   "uri": "data:image/png;base64," + base64.b64encode(png).decode()})
        self.doc["samplers"].append({"magFilter": mag, "minFilter": min_,
                                     "wrapS": wrap, "wrapT": wrap})
        self.doc["textures"].append({"name": name, "sampler": len(self.doc["samplers"]) - 1,
                                     "source": len(self.doc["images"]) - 1})
        return len(self.doc["textures"]) - 1

    def material(self, name, base, emissive_radiance=None, metallic=0.0, roughness=1.0,
                 specular=0.0, base_tex=None, tex_transform=None, transmission=None,
                 ior=None, volume=None):
        """specular: KHR_materials_specular.specularFactor, None = extension omitted
        (glTF default 1).  base_tex: baseColorTexture index (TEXCOORD_0).
        tex_transform: KHR_texture_transform dict of the baseColorTexture.
        transmission / ior / volume: KHR_materials_transmission factor,
        KHR_materials_ior ior, KHR_materials_volume dict (None = omitted)."""
        mat = {
            "name": name,
            "pbrMetallicRoughness": {
                "baseColorFactor": [float(base[0]), float(base[1]), float(base[2]), 1.0],
                "metallicFactor": float(metallic),
                "roughnessFactor": float(roughness),
            },
            "extensions": {},
        }
        if base_tex is not None:
            mat["pbrMetallicRoughness"]["baseColorTexture"] = {"index": int(base_tex)}
            if tex_transform is not None:
                self.use_extension("KHR_texture_transform")
                mat["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
                    "KHR_texture_transform": dict(tex_transform)}
        if transmission is not None:
            self.use_extension("KHR_materials_transmission")
            mat["extensions"]["KHR_materials_transmission"] = {
                "transmissionFactor": float(transmission)}
        if ior is not None:
            self.use_extension("KHR_materials_ior")
            mat["extensions"]["KHR_materials_ior"] = {"ior": float(ior)}
        if volume is not None:
            self.use_extension("KHR_materials_volume")
            mat["extensions"]["KHR_materials_volume"] = dict(volume)
        if specular is not None:
            mat["extensions"]["KHR_materials_specular"] = {"specularFactor": float(specular)}
        if emissive_radiance is not None:
            m = max(emissive_radiance)
            mat["emissiveFactor"] = [float(c / m) for c in emissive_radiance]
            mat["extensions"]["KHR_materials_emissive_strength"] = {
                "emissiveStrength": float(m)}
        if not mat["extensions"]:
            del mat["extensions"]
        self.doc["materials"].append(mat)
        return len(self.doc["materials"]) - 1

    def mesh(self, name, geom, material):
        attrs, ind = geom
        self.doc["meshes"].append({"name": name, "primitives": [
            {"attributes": dict(attrs), "indices": ind, "material": material,
             "mode": TRIANGLES}]})
        return len(self.doc["meshes"]) - 1

    def node(self, **kw):
        self.doc["nodes"].append({k: v for k, v in kw.items() if v is not None})
        return len(self.doc["nodes"]) - 1

    def camera(self, name, yfov_deg, znear=0.01):
        self.doc["cameras"].append({"name": name, "type": "perspective",
                                    "perspective": {"yfov": math.radians(yfov_deg),
                                                    "znear": znear}})
        return len(self.doc["cameras"]) - 1

    def finish(self, children):
        root = self.node(name="root", children=children)
        self.doc["scenes"].append({"name": "scene", "nodes": [root]})
        while len(self.blob) % 4:
            self.blob.append(0)
        uri = "data:application/octet-stream;base64," + base64.b64encode(bytes(self.blob)).decode()
        self.doc["buffers"].append({"byteLength": len(self.blob), "uri": uri})
        return self.doc


# ---------------------------------------------------------------------------
# scenes
# ---------------------------------------------------------------------------
def build_cornell(variant="cornell"):
    """variant 'cornell' (the reference scene), 'glossy' (GGX boxes and floor)
    or 'thin_shelf' (no boxes, a thin plate above the floor).  The cornell
    variant's output must stay byte-identical: only add things behind ifs."""
    g = GltfBuilder()
    white = g.material("white", CORNELL_WHITE)
    red = g.material("red", CORNELL_RED)
    green = g.material("green", CORNELL_GREEN)
    light = g.material("light", (0.0, 0.0, 0.0), CORNELL_LIGHT_RADIANCE)
    if variant == "glossy":
        m_tall = g.material("tall_box_metal_ggx", **GLOSSY_TALL)
        m_short = g.material("short_box_glossy_dielectric", **GLOSSY_SHORT)
        m_floorg = g.material("floor_glossy_dielectric", **GLOSSY_FLOOR)
    elif variant == "thin_shelf":
        shelf_mat = g.material("shelf_white_0.8", (SHELF_ALBEDO,) * 3)

    q = unit_quad()                       # [-1,1]^2, z = 0, front +z
    quad_geom = g.geometry(*q, UNSIGNED_SHORT)
    if variant != "thin_shelf":
        box_geom = g.geometry(*cube(1.0), UNSIGNED_SHORT)   # outward cube [-1,1]^3

    # The white quad mesh is instanced by three nodes (floor, ceiling, back),
    # the white cube mesh by two nodes (small box, large box).
    m_white_quad = g.mesh("white_quad", quad_geom, white)
    m_red_quad = g.mesh("red_quad", quad_geom, red)
    m_green_quad = g.mesh("green_quad", quad_geom, green)
    m_light = g.mesh("light_quad", quad_geom, light)
    m_floor = m_white_quad
    if variant == "cornell":
        m_box = g.mesh("white_box", box_geom, white)
    elif variant == "glossy":
        m_box_tall = g.mesh("tall_box", box_geom, m_tall)
        m_box_short = g.mesh("short_box", box_geom, m_short)
        m_floor = g.mesh("floor_quad", quad_geom, m_floorg)
    else:
        m_shelf = g.mesh("shelf", g.geometry(*box(SHELF_MIN, SHELF_MAX), UNSIGNED_SHORT),
                         shelf_mat)

    kids = []
    # walls: TRS nodes, same transforms as mi.cornell_box() rectangles
    kids.append(g.node(name="floor", mesh=m_floor, translation=[0.0, -1.0, 0.0],
                       rotation=quat_axis_angle((1, 0, 0), -90)))
    kids.append(g.node(name="ceiling", mesh=m_white_quad, translation=[0.0, 1.0, 0.0],
                       rotation=quat_axis_angle((1, 0, 0), 90)))
    kids.append(g.node(name="back_wall", mesh=m_white_quad, translation=[0.0, 0.0, -1.0]))
    kids.append(g.node(name="green_wall", mesh=m_green_quad, translation=[1.0, 0.0, 0.0],
                       rotation=quat_axis_angle((0, 1, 0), -90)))
    kids.append(g.node(name="red_wall", mesh=m_red_quad, translation=[-1.0, 0.0, 0.0],
                       rotation=quat_axis_angle((0, 1, 0), 90)))
    # light: matrix node. Rx(+90) turns the +z front face to -y (down).
    lm = (mat_translate(CORNELL_LIGHT_CENTER) @ mat_rotate((1, 0, 0), 90)
          @ mat_scale((CORNELL_LIGHT_HALF, CORNELL_LIGHT_HALF, 1.0)))
    kids.append(g.node(name="light", mesh=m_light, matrix=gltf_matrix(lm)))
    if variant == "thin_shelf":
        # plate baked in world space (identity node), 24 vertices
        kids.append(g.node(name="shelf", mesh=m_shelf))
    else:
        small = m_box if variant == "cornell" else m_box_short
        large = m_box if variant == "cornell" else m_box_tall
        # small box: TRS (uniform scale)
        kids.append(g.node(name="small_box", mesh=small, translation=[0.335, -0.7, 0.38],
                           rotation=quat_axis_angle((0, 1, 0), -17), scale=[0.3, 0.3, 0.3]))
        # large box: matrix (rotation + non-uniform scale -> normals need inverse transpose)
        bm = (mat_translate((-0.33, -0.4, -0.28)) @ mat_rotate((0, 1, 0), 18.25)
              @ mat_scale((0.3, 0.61, 0.3)))
        kids.append(g.node(name="large_box", mesh=large, matrix=gltf_matrix(bm)))
    cam = g.camera("camera", CORNELL_YFOV_DEG)
    kids.append(g.node(name="camera", camera=cam, translation=list(CORNELL_CAMERA_POS)))
    return g.finish(kids)


MOTION_SHUTTER = (0.0, 1.0)            # the keys' time span, seconds
MOTION_SLIDE_X = (-0.45, 0.45)         # the small box's x at the first and last key


def animation_data(g, values, type_):
    """An accessor of animation keys or values (no bufferView target, as glTF
    asks for non-vertex data); SCALAR inputs get min/max."""
    a = np.ascontiguousarray(values, dtype="<f4")
    g.doc["bufferViews"].append({"buffer": 0, "byteOffset": 0, "byteLength": 0})
    view = len(g.doc["bufferViews"]) - 1
    while len(g.blob) % 4:
        g.blob.append(0)
    g.doc["bufferViews"][view].update(byteOffset=len(g.blob), byteLength=a.nbytes)
    g.blob += a.tobytes()
    acc = {"bufferView": view, "componentType": FLOAT, "count": int(a.shape[0]), "type": type_}
    if type_ == "SCALAR":
        acc["min"] = [float(a.min())]
        acc["max"] = [float(a.max())]
    return g._accessor(acc)


def build_motion_blur():
    """The Cornell box's walls and light with two animated boxes (LINEAR keys
    over MOTION_SHUTTER): a small box sliding along x and a tall box turning
    90 degrees about y (three keys, 45 degrees apart, so slerp has no choice of
    arc).  The motion-blur scene of tests/test_motion_blur.cpp and of the
    Mitsuba reference tests/reference/motion_blur_64 (mean of stills)."""
    g = GltfBuilder()
    white = g.material("white", CORNELL_WHITE)
    red = g.material("red", CORNELL_RED)
    green = g.material("green", CORNELL_GREEN)
    light = g.material("light", (0.0, 0.0, 0.0), CORNELL_LIGHT_RADIANCE)
    quad_geom = g.geometry(*unit_quad(), UNSIGNED_SHORT)
    box_geom = g.geometry(*cube(1.0), UNSIGNED_SHORT)
    m_white_quad = g.mesh("white_quad", quad_geom, white)
    m_red_quad = g.mesh("red_quad", quad_geom, red)
    m_green_quad = g.mesh("green_quad", quad_geom, green)
    m_light = g.mesh("light_quad", quad_geom, light)
    m_box = g.mesh("white_box", box_geom, white)
    kids = [
        g.node(name="floor", mesh=m_white_quad, translation=[0.0, -1.0, 0.0],
               rotation=quat_axis_angle((1, 0, 0), -90)),
        g.node(name="ceiling", mesh=m_white_quad, translation=[0.0, 1.0, 0.0],
               rotation=quat_axis_angle((1, 0, 0), 90)),
        g.node(name="back_wall", mesh=m_white_quad, translation=[0.0, 0.0, -1.0]),
        g.node(name="green_wall", mesh=m_green_quad, translation=[1.0, 0.0, 0.0],
               rotation=quat_axis_angle((0, 1, 0), -90)),
        g.node(name="red_wall", mesh=m_red_quad, translation=[-1.0, 0.0, 0.0],
               rotation=quat_axis_angle((0, 1, 0), 90)),
    ]
    lm = (mat_translate(CORNELL_LIGHT_CENTER) @ mat_rotate((1, 0, 0), 90)
          @ mat_scale((CORNELL_LIGHT_HALF, CORNELL_LIGHT_HALF, 1.0)))
    kids.append(g.node(name="light", mesh=m_light, matrix=gltf_matrix(lm)))
    slide = g.node(name="sliding_box", mesh=m_box, translation=[MOTION_SLIDE_X[0], -0.75, 0.3],
                   scale=[0.25, 0.25, 0.25])
    turn = g.node(name="turning_box", mesh=m_box, translation=[0.3, -0.4, -0.4],
                  scale=[0.22, 0.6, 0.22])
    kids += [slide, turn]
    cam = g.camera("camera", CORNELL_YFOV_DEG)
    kids.append(g.node(name="camera", camera=cam, translation=list(CORNELL_CAMERA_POS)))
    t0, t1 = MOTION_SHUTTER
    two = animation_data(g, [t0, t1], "SCALAR")
    three = animation_data(g, [t0, 0.5 * (t0 + t1), t1], "SCALAR")
    moves = animation_data(g, [[MOTION_SLIDE_X[0], -0.75, 0.3], [MOTION_SLIDE_X[1], -0.75, 0.3]], "VEC3")
    turns = animation_data(g, [quat_axis_angle((0, 1, 0), a) for a in (0.0, 45.0, 90.0)], "VEC4")
    g.doc["animations"] = [{
        "name": "motion",
        "samplers": [{"input": two, "output": moves, "interpolation": "LINEAR"},
                     {"input": three, "output": turns, "interpolation": "LINEAR"}],
        "channels": [{"sampler": 0, "target": {"node": slide, "path": "translation"}},
                     {"sampler": 1, "target": {"node": turn, "path": "rotation"}}],
    }]
    return g.finish(kids)


def build_furnace():
    g = GltfBuilder()
    enclosure = g.material("enclosure_emitter", (0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    grey = g.material("grey_albedo_0.5", (FURNACE_ALBEDO,) * 3)
    enc_geom = g.geometry(*cube(FURNACE_ENCLOSURE_HALF, inward=True), UNSIGNED_SHORT)
    spos, sidx = icosphere(ICOSPHERE_LEVEL)
    sph_geom = g.geometry(spos, None, sidx, UNSIGNED_INT)   # no NORMAL on purpose
    m_enc = g.mesh("enclosure", enc_geom, enclosure)
    m_sph = g.mesh("icosphere_l3", sph_geom, grey)
    kids = [g.node(name="enclosure", mesh=m_enc),
            g.node(name="sphere", mesh=m_sph, matrix=gltf_matrix(np.eye(4)))]
    cam = g.camera("camera", FURNACE_YFOV_DEG)
    kids.append(g.node(name="camera", camera=cam, translation=list(FURNACE_CAMERA_POS)))
    return g.finish(kids)


def build_glossy():
    return build_cornell("glossy")


def build_thin_shelf():
    return build_cornell("thin_shelf")


def build_checker():
    g = GltfBuilder()
    tex = g.texture_png("checker_256_16x16", png_rgb8(checker_image()))
    white = g.material("white_0.8", (CHECKER_WALL,) * 3)
    floor = g.material("floor_checker", (1.0, 1.0, 1.0), base_tex=tex)
    light = g.material("light_up", (0.0, 0.0, 0.0), (CHECKER_LIGHT_STRENGTH,) * 3)

    q = unit_quad()                       # [-1,1]^2, z = 0, front +z
    quad_geom = g.geometry(*q, UNSIGNED_SHORT)
    floor_geom = g.geometry(*q, UNSIGNED_SHORT, uv=quad_uv())
    m_white = g.mesh("white_quad", quad_geom, white)
    m_floor = g.mesh("floor_quad", floor_geom, floor)
    m_light = g.mesh("light_quad", quad_geom, light)

    kids = []
    # Floor: Rx(-90) turns front +z to +y and local +y to world -z, so
    # u = 0..1 along +x and v = 0 at the back wall (z=-1) .. 1 at z=+1.
    kids.append(g.node(name="floor", mesh=m_floor, translation=[0.0, -1.0, 0.0],
                       rotation=quat_axis_angle((1, 0, 0), -90)))
    kids.append(g.node(name="ceiling", mesh=m_white, translation=[0.0, 1.0, 0.0],
                       rotation=quat_axis_angle((1, 0, 0), 90)))
    kids.append(g.node(name="back_wall", mesh=m_white, translation=[0.0, 0.0, -1.0]))
    kids.append(g.node(name="front_wall", mesh=m_white, translation=[0.0, 0.0, 1.0],
                       rotation=quat_axis_angle((0, 1, 0), 180)))
    kids.append(g.node(name="right_wall", mesh=m_white, translation=[1.0, 0.0, 0.0],
                       rotation=quat_axis_angle((0, 1, 0), -90)))
    kids.append(g.node(name="left_wall", mesh=m_white, translation=[-1.0, 0.0, 0.0],
                       rotation=quat_axis_angle((0, 1, 0), 90)))
    # light: front face up (+y), so only the ceiling is lit directly
    kids.append(g.node(name="light", mesh=m_light, translation=list(CHECKER_LIGHT_CENTER),
                       rotation=quat_axis_angle((1, 0, 0), -90),
                       scale=[CHECKER_LIGHT_HALF, CHECKER_LIGHT_HALF, 1.0]))
    cam = g.camera("camera", CHECKER_YFOV_DEG)
    kids.append(g.node(name="camera", camera=cam, translation=list(CHECKER_CAMERA_POS),
                       rotation=quat_look_at(CHECKER_CAMERA_POS, CHECKER_CAMERA_TARGET)))
    return g.finish(kids)


# ---------------------------------------------------------------------------
# real-content scenes: punctual lights, environment, glass, texture transform.
# Every scene is open (no enclosing room) and has no emitter beyond the one
# named, so what reaches the camera is that light's.  All non-glass materials
# are Lambertian (metallic 0, specularFactor 0).  Geometry is baked in world
# space unless a node transform is part of what is tested.
# ---------------------------------------------------------------------------
LIGHT_FLOOR = (0.7, 0.7, 0.7)
LIGHT_WALL_BACK = (0.7, 0.5, 0.3)
LIGHT_WALL_LEFT = (0.3, 0.6, 0.4)

POINT_POS = (0.3, 0.9, -0.2)
POINT_COLOR = (1.0, 0.85, 0.7)
POINT_INTENSITY = 1.5                 # W/sr (used numerically)

SPOT_POS = (0.2, 1.7, 0.6)
SPOT_TARGET = (-0.2, 0.2, -1.5)       # toward the floor-wall corner
SPOT_OUTER = 0.5                      # rad
SPOT_INNER = SPOT_OUTER - 0.001       # hard edge in both renderers
SPOT_COLOR = (1.0, 1.0, 1.0)
SPOT_INTENSITY = 8.0                  # W/sr

SUN_DIR = (0.5, -1.0, -0.35)          # direction the light travels (node -Z)
SUN_COLOR = (1.0, 0.95, 0.85)
SUN_IRRADIANCE = 3.0                  # W/m^2
SUN_BOX = ((-0.3, 0.0, -0.3), (0.3, 0.6, 0.3))

# env_sun.gltf + env_sun.hdr / env_sun.exr: equirect sky, Mitsuba envmap
# convention (notes/environment-and-materials-design.md): u = atan2(d.x, -d.z) / 2pi, v = acos(d.y) / pi,
# row 0 = zenith; texel (row j, column i) covers theta in [j, j+1] pi / H and
# phi in [i, i+1] 2pi / W.
ENV_W, ENV_H = 128, 64
ENV_ZENITH = (0.25, 0.45, 0.9)
ENV_HORIZON = (0.8, 0.85, 0.95)
ENV_GROUND = (0.12, 0.1, 0.08)        # every row below the horizon: constant
ENV_SUN_ROWS = (15, 17)               # rows [15, 17): theta ~ 42..48 deg
ENV_SUN_COLS = (37, 40)               # columns [37, 40): u ~ 0.29..0.31 (toward +X)
ENV_SUN_RADIANCE = (600.0, 560.0, 500.0)
ENV_FLOOR = (0.6, 0.6, 0.6)
ENV_SPHERE = (0.8, 0.3, 0.2)
ENV_BOX = (0.2, 0.5, 0.8)

GLASS_IOR = 1.5
GLASS_SPHERE_CENTER = (-0.45, 0.36, 0.0)
GLASS_SPHERE_RADIUS = 0.35
GLASS_SLAB = ((0.1, 0.05, -0.1), (0.9, 0.65, 0.05))   # 0.15 thick along z
GLASS_SLAB_ATTENUATION_COLOR = (0.8, 0.5, 0.2)
GLASS_SLAB_ATTENUATION_DISTANCE = 0.15
GLASS_LIGHT_Y = 2.0
GLASS_LIGHT_HALF = 0.8
GLASS_LIGHT_RADIANCE = (4.0, 4.0, 4.0)

TT_TEX = 8                            # 8x8 texels, LINEAR (no mipmaps), REPEAT
TT_TRANSFORM = {"offset": [0.15, -0.2], "rotation": 0.4, "scale": [1.7, 1.3]}
TT_LIGHT_Y = 1.5
TT_LIGHT_HALF = 0.5
TT_LIGHT_RADIANCE = (3.0, 3.0, 3.0)


# dof.gltf: a room open toward the camera, a checker floor receding from it, three boxes at
# near, focus and far depths, lit by a ceiling light (direct) and the walls (indirect).  The
# thin-lens references focus on the middle box (DOF_FOCUS_DISTANCE along the view axis).
DOF_HALF = 2.5                        # floor x, z in [-2.5, 2.5]; walls up to DOF_HEIGHT
DOF_HEIGHT = 2.5
DOF_WALL_BACK = (0.55, 0.55, 0.6)
DOF_WALL_LEFT = (0.7, 0.25, 0.2)
DOF_WALL_RIGHT = (0.2, 0.5, 0.3)
DOF_LIGHT_CENTER = (0.0, DOF_HEIGHT - 0.01, -0.5)
DOF_LIGHT_HALF = 0.6
DOF_LIGHT_RADIANCE = (12.0, 11.0, 9.0)
DOF_CAMERA_POS = (0.0, 0.9, 2.6)
DOF_CAMERA_TARGET = (0.0, 0.35, -1.0)
DOF_YFOV_DEG = 40.0
# (centre, half size, y rotation in degrees, albedo): near, focus, far
DOF_BOXES = (((-0.32, 0.15, 1.15), (0.15, 0.15, 0.15), 30.0, (0.8, 0.45, 0.15)),
             ((0.15, 0.2, 0.0), (0.2, 0.2, 0.2), -20.0, (0.2, 0.35, 0.8)),
             ((0.7, 0.4, -1.6), (0.25, 0.4, 0.25), 15.0, (0.85, 0.75, 0.25)))


def lambert(g, name, rgb):
    return g.material(name, rgb)


def baked_mesh(g, name, parts, material, uv=None):
    pos, nrm, idx = merge(parts) if isinstance(parts, list) else parts
    return g.mesh(name, g.geometry(pos, nrm, idx, UNSIGNED_SHORT, uv=uv), material)


def floor_quad(half, y=0.0):
    """Quad in the plane y, front +y, u along +x, v along -z."""
    return quad((0.0, y, 0.0), (half, 0, 0), (0, 0, -half))


def build_point_light():
    g = GltfBuilder()
    floor = lambert(g, "floor", LIGHT_FLOOR)
    back = lambert(g, "back_wall", LIGHT_WALL_BACK)
    left = lambert(g, "left_wall", LIGHT_WALL_LEFT)
    kids = [g.node(name="floor", mesh=baked_mesh(g, "floor", floor_quad(1.0), floor)),
            g.node(name="back_wall", mesh=baked_mesh(
                g, "back_wall", quad((0, 1, -1), (1, 0, 0), (0, 1, 0)), back)),
            g.node(name="left_wall", mesh=baked_mesh(
                g, "left_wall", quad((-1, 1, 0), (0, 1, 0), (0, 0, 1)), left))]
    li = g.light("point", "point", POINT_COLOR, POINT_INTENSITY)
    kids.append(g.node(name="point_light", translation=list(POINT_POS),
                       extensions={"KHR_lights_punctual": {"light": li}}))
    eye, target = (0.0, 1.2, 2.8), (0.0, 0.4, -0.2)
    cam = g.camera("camera", 40.0)
    kids.append(g.node(name="camera", camera=cam, translation=list(eye),
                       rotation=quat_look_at(eye, target)))
    return g.finish(kids)


def build_spot_light():
    """The cone covers the floor-wall corner, so the hard edge crosses both and
    every point in view gets indirect light from a directly lit surface (not
    only by rare long paths, which would make per-pixel variance estimates
    unreliable)."""
    g = GltfBuilder()
    floor = lambert(g, "floor", LIGHT_FLOOR)
    back = lambert(g, "back_wall", LIGHT_WALL_BACK)
    left = lambert(g, "left_wall", LIGHT_WALL_LEFT)
    kids = [g.node(name="floor", mesh=baked_mesh(g, "floor", floor_quad(1.5), floor)),
            g.node(name="back_wall", mesh=baked_mesh(
                g, "back_wall", quad((0, 1.5, -1.5), (1.5, 0, 0), (0, 1.5, 0)), back)),
            g.node(name="left_wall", mesh=baked_mesh(
                g, "left_wall", quad((-1.5, 1.5, 0), (0, 1.5, 0), (0, 0, 1.5)), left))]
    li = g.light("spot", "spot", SPOT_COLOR, SPOT_INTENSITY, SPOT_INNER, SPOT_OUTER)
    # The light shines along the node's local -Z, as a camera looks: the same quaternion.
    kids.append(g.node(name="spot_light", translation=list(SPOT_POS),
                       rotation=quat_look_at(SPOT_POS, SPOT_TARGET, up=(0.0, 0.0, -1.0)),
                       extensions={"KHR_lights_punctual": {"light": li}}))
    eye, target = (0.3, 1.6, 3.0), (-0.1, 0.5, -0.5)
    cam = g.camera("camera", 50.0)
    kids.append(g.node(name="camera", camera=cam, translation=list(eye),
                       rotation=quat_look_at(eye, target)))
    return g.finish(kids)


def build_sun_light():
    """A back wall (facing +z) and a right wall (facing -x) that the sun lights
    directly, so every floor point gets frequent indirect light."""
    g = GltfBuilder()
    floor = lambert(g, "floor", LIGHT_FLOOR)
    boxm = lambert(g, "box", (0.8, 0.8, 0.8))
    back = lambert(g, "back_wall", LIGHT_WALL_BACK)
    right = lambert(g, "right_wall", LIGHT_WALL_LEFT)
    kids = [g.node(name="floor", mesh=baked_mesh(g, "floor", floor_quad(2.0), floor)),
            g.node(name="back_wall", mesh=baked_mesh(
                g, "back_wall", quad((0, 1, -2), (2, 0, 0), (0, 1, 0)), back)),
            g.node(name="right_wall", mesh=baked_mesh(
                g, "right_wall", quad((2, 1, 0), (0, 0, 2), (0, 1, 0)), right))]
    lo, hi = SUN_BOX
    kids.append(g.node(name="box", mesh=g.mesh("box", g.geometry(*box(lo, hi), UNSIGNED_SHORT), boxm),
                       rotation=quat_axis_angle((0, 1, 0), 25)))
    li = g.light("sun", "directional", SUN_COLOR, SUN_IRRADIANCE)
    # position is irrelevant for a directional light: put it somewhere odd on purpose
    kids.append(g.node(name="sun", translation=[5.0, 7.0, -3.0],
                       rotation=quat_look_at((0, 0, 0), SUN_DIR, up=(0.0, 0.0, -1.0)),
                       extensions={"KHR_lights_punctual": {"light": li}}))
    eye, target = (-0.6, 2.0, 3.4), (0.2, 0.4, -0.5)
    cam = g.camera("camera", 45.0)
    kids.append(g.node(name="camera", camera=cam, translation=list(eye),
                       rotation=quat_look_at(eye, target)))
    return g.finish(kids)


def env_sky_image():
    """(ENV_H, ENV_W, 3) float64 radiance, before RGBE quantisation: a sky
    gradient in theta (with a gentle azimuthal term, so that a mirrored or
    shifted u shows), a constant ground below the horizon and a sun block."""
    j = np.arange(ENV_H)
    i = np.arange(ENV_W)
    theta = (j + 0.5) / ENV_H * math.pi
    phi = (i + 0.5) / ENV_W * 2.0 * math.pi
    dx = np.sin(theta)[:, None] * np.sin(phi)[None, :]          # d.x of the texel centre
    t = np.clip(np.cos(theta), 0.0, 1.0)[:, None] ** 0.5          # 1 at the zenith, 0 at the horizon
    sky = (np.asarray(ENV_HORIZON)[None, None, :] * (1 - t[..., None])
           + np.asarray(ENV_ZENITH)[None, None, :] * t[..., None])
    sky = sky * (1.0 + 0.3 * np.clip(-dx, 0.0, 1.0))[..., None]  # brighter toward -X
    img = np.where((theta < math.pi / 2)[:, None, None], sky, np.asarray(ENV_GROUND)[None, None, :])
    img = np.broadcast_to(img, (ENV_H, ENV_W, 3)).copy()
    r0, r1 = ENV_SUN_ROWS
    c0, c1 = ENV_SUN_COLS
    img[r0:r1, c0:c1, :] = ENV_SUN_RADIANCE
    return img


def rgbe_encode(img):
    """float (H, W, 3) -> uint8 (H, W, 4) RGBE as Radiance writes it; the
    decoder is stb_image's: value = byte * 2^(e - 136) (no +0.5)."""
    img = np.asarray(img, dtype=np.float64)
    m = img.max(axis=2)
    out = np.zeros(img.shape[:2] + (4,), dtype=np.uint8)
    ok = m > 1e-32
    mant, ex = np.frexp(m[ok])                    # m = mant * 2^ex, mant in [0.5, 1)
    scale = 256.0 / np.ldexp(1.0, ex)             # byte = floor(v * 256 / 2^ex)
    out[ok, :3] = np.clip(np.floor(img[ok] * scale[:, None]), 0, 255).astype(np.uint8)
    out[ok, 3] = (ex + 128).astype(np.uint8)
    return out


def rgbe_decode(rgbe):
    rgbe = np.asarray(rgbe)
    e = rgbe[..., 3].astype(np.int32)
    f = np.where(e > 0, np.ldexp(1.0, e - 136), 0.0)
    return rgbe[..., :3].astype(np.float64) * f[..., None]


def hdr_bytes(rgbe):
    """Radiance .hdr with new-style RLE scanlines (literal runs only)."""
    h, w, _ = rgbe.shape
    assert 8 <= w < 32768
    out = bytearray(b"#?RADIANCE\n# rfpt tools/make_assets.py (CC0-1.0)\n"
                    b"FORMAT=32-bit_rle_rgbe\n\n" + f"-Y {h} +X {w}\n".encode("ascii"))
    for y in range(h):
        out += bytes([2, 2, w >> 8, w & 255])
        for c in range(4):
            row = rgbe[y, :, c].tobytes()
            for k in range(0, w, 128):
                chunk = row[k:k + 128]
                out += bytes([len(chunk)]) + chunk
    return bytes(out)


def hdr_decode(data):
    """Decoder for what hdr_bytes writes (self-check)."""
    head, _, rest = data.partition(b"\n\n")
    dims, _, body = rest.partition(b"\n")
    _, h, _, w = dims.split()
    h, w = int(h), int(w)
    out = np.zeros((h, w, 4), dtype=np.uint8)
    p = 0
    for y in range(h):
        assert body[p:p + 4] == bytes([2, 2, w >> 8, w & 255])
        p += 4
        for c in range(4):
            x = 0
            while x < w:
                n = body[p]
                assert 0 < n <= 128
                out[y, x:x + n, c] = np.frombuffer(body[p + 1:p + 1 + n], dtype=np.uint8)
                p += 1 + n
                x += n
    assert p == len(body)
    return out


def exr_bytes(img):
    """OpenEXR 2.0, scanline, NO_COMPRESSION, channels B, G, R FLOAT; rows top first."""
    img = np.ascontiguousarray(img, dtype="<f4")
    h, w, _ = img.shape

    def attr(name, type_, value):
        return name.encode() + b"\0" + type_.encode() + b"\0" + struct.pack("<i", len(value)) + value
    chl = b"".join(c.encode() + b"\0" + struct.pack("<iB3xii", 2, 0, 1, 1) for c in "BGR") + b"\0"
    header = (b"\x76\x2f\x31\x01" + struct.pack("<I", 2)
              + attr("channels", "chlist", chl)
              + attr("compression", "compression", b"\0")
              + attr("dataWindow", "box2i", struct.pack("<iiii", 0, 0, w - 1, h - 1))
              + attr("displayWindow", "box2i", struct.pack("<iiii", 0, 0, w - 1, h - 1))
              + attr("lineOrder", "lineOrder", b"\0")
              + attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
              + attr("screenWindowCenter", "v2f", struct.pack("<ff", 0.0, 0.0))
              + attr("screenWindowWidth", "float", struct.pack("<f", 1.0))
              + b"\0")
    line = 8 + w * 3 * 4
    first = len(header) + 8 * h
    table = b"".join(struct.pack("<Q", first + y * line) for y in range(h))
    blocks = b"".join(struct.pack("<ii", y, w * 12)
                      + img[y, :, 2].tobytes() + img[y, :, 1].tobytes() + img[y, :, 0].tobytes()
                      for y in range(h))
    return header + table + blocks


def exr_decode(data, w, h):
    """Pixels of what exr_bytes writes (self-check; the header is not parsed)."""
    line = 8 + w * 12
    start = len(data) - h * line
    out = np.zeros((h, w, 3), dtype=np.float32)
    for y in range(h):
        p = start + y * line
        yy, n = struct.unpack("<ii", data[p:p + 8])
        assert yy == y and n == w * 12
        px = np.frombuffer(data[p + 8:p + 8 + n], dtype="<f4").reshape(3, w)
        out[y] = px[::-1].T
    return out


def env_images():
    """(hdr bytes, exr bytes, float32 image): the same radiance in both files
    (the EXR holds the RGBE-decoded values, exact in float32)."""
    rgbe = rgbe_encode(env_sky_image())
    lin = rgbe_decode(rgbe).astype(np.float32)
    assert np.array_equal(lin.astype(np.float64), rgbe_decode(rgbe))
    return hdr_bytes(rgbe), exr_bytes(lin), lin


def build_env_sun():
    g = GltfBuilder()
    floor = lambert(g, "floor", ENV_FLOOR)
    sph = lambert(g, "sphere", ENV_SPHERE)
    boxm = lambert(g, "box", ENV_BOX)
    kids = [g.node(name="floor", mesh=baked_mesh(g, "floor", floor_quad(4.0), floor))]
    spos, sidx = icosphere(2)
    kids.append(g.node(name="sphere", mesh=g.mesh("icosphere_l2_flat", g.geometry(
        spos, None, sidx, UNSIGNED_SHORT), sph), translation=[-0.5, 0.4, 0.0],
        scale=[0.4, 0.4, 0.4]))
    kids.append(g.node(name="box", mesh=g.mesh("box", g.geometry(
        *box((-0.25, 0.0, -0.25), (0.25, 0.5, 0.25)), UNSIGNED_SHORT), boxm),
        translation=[0.5, 0.0, 0.1], rotation=quat_axis_angle((0, 1, 0), 30)))
    # Looks down enough that every ray leaving the 8x8 floor sees the constant
    # ground of the environment (theta > 95 deg), none the sky gradient.
    eye, target = (0.0, 1.6, 3.2), (0.0, 0.1, 0.0)
    cam = g.camera("camera", 40.0)
    kids.append(g.node(name="camera", camera=cam, translation=list(eye),
                       rotation=quat_look_at(eye, target)))
    return g.finish(kids)


def build_glass():
    g = GltfBuilder()
    floor = lambert(g, "floor", (0.7, 0.7, 0.7))
    wall = lambert(g, "back_wall", (0.7, 0.65, 0.5))
    light = g.material("light", (0.0, 0.0, 0.0), GLASS_LIGHT_RADIANCE)
    glass = g.material("glass_sphere", (1.0, 1.0, 1.0), roughness=0.0, specular=None,
                       transmission=1.0, ior=GLASS_IOR,
                       volume={"thicknessFactor": 2.0 * GLASS_SPHERE_RADIUS})
    slab = g.material("glass_slab_absorbing", (1.0, 1.0, 1.0), roughness=0.0, specular=None,
                      transmission=1.0, ior=GLASS_IOR,
                      volume={"thicknessFactor": GLASS_SLAB[1][2] - GLASS_SLAB[0][2],
                              "attenuationColor": list(GLASS_SLAB_ATTENUATION_COLOR),
                              "attenuationDistance": GLASS_SLAB_ATTENUATION_DISTANCE})
    kids = [g.node(name="floor", mesh=baked_mesh(g, "floor", floor_quad(2.0), floor)),
            g.node(name="back_wall", mesh=baked_mesh(
                g, "back_wall", quad((0, 1, -1.2), (2, 0, 0), (0, 1, 0)), wall)),
            g.node(name="light", mesh=baked_mesh(
                g, "light", quad((0, GLASS_LIGHT_Y, 0), (GLASS_LIGHT_HALF, 0, 0),
                                 (0, 0, GLASS_LIGHT_HALF)), light))]
    spos, sidx = icosphere(ICOSPHERE_LEVEL)   # flat facets: no shading-normal conventions involved
    kids.append(g.node(name="glass_sphere", mesh=g.mesh("icosphere_l3_flat", g.geometry(
        spos, None, sidx, UNSIGNED_SHORT), glass), translation=list(GLASS_SPHERE_CENTER),
        scale=[GLASS_SPHERE_RADIUS] * 3))
    kids.append(g.node(name="glass_slab", mesh=g.mesh("slab", g.geometry(
        *box(*GLASS_SLAB), UNSIGNED_SHORT), slab)))
    eye, target = (0.0, 0.9, 2.6), (0.0, 0.35, 0.0)
    cam = g.camera("camera", 40.0)
    kids.append(g.node(name="camera", camera=cam, translation=list(eye),
                       rotation=quat_look_at(eye, target)))
    return g.finish(kids)


def tt_image():
    """8x8 texels of bytes 0 or 255 only: R where the column is >= 4 or
    (column + 2 row) % 3 == 0, G where the row is >= 4, B on a checkerboard and
    the top-left 2x2 corner; no symmetry survives a flip or a transpose.  Only
    0 and 255 because those decode exactly everywhere: lavapipe's sRGB texture
    decoding of intermediate bytes is off by 0.1-0.4 %, enough to fail a
    4-standard-error image-mean test at 1024 spp (measured with this scene
    without its transform against Mitsuba: -4.6 sigma with the earlier ramp
    texture, +0.8 sigma with this one; +0.5 sigma with LINEAR filtering)."""
    j, i = np.mgrid[0:TT_TEX, 0:TT_TEX]
    img = np.zeros((TT_TEX, TT_TEX, 3), dtype=np.uint8)
    img[..., 0] = np.where((i >= 4) | ((i + 2 * j) % 3 == 0), 255, 0)
    img[..., 1] = np.where(j >= 4, 255, 0)
    img[..., 2] = np.where(((i + j) % 2 == 0) | ((i < 2) & (j < 2)), 255, 0)
    return img


def build_tex_transform():
    g = GltfBuilder()
    # LINEAR, not NEAREST: with nearest texels, a pixel that overlaps a black texel's neighbour
    # by a tiny fraction gets light in that channel only by rare pixel-jitter events, which
    # 1024 samples often miss (a Mitsuba-vs-Mitsuba z-test had 17 values beyond 5 sigma);
    # bilinear filtering makes every value a continuous function of the sample position.
    tex = g.texture_png("tt_8x8", png_rgb8(tt_image()), mag=LINEAR, min_=LINEAR)
    plane = g.material("plane_textured", (1.0, 1.0, 1.0), base_tex=tex,
                       tex_transform=TT_TRANSFORM)
    light = g.material("light", (0.0, 0.0, 0.0), TT_LIGHT_RADIANCE)
    kids = [g.node(name="plane", mesh=baked_mesh(g, "plane", floor_quad(1.0), plane, uv=quad_uv())),
            g.node(name="light", mesh=baked_mesh(
                g, "light", quad((0, TT_LIGHT_Y, 0), (TT_LIGHT_HALF, 0, 0),
                                 (0, 0, TT_LIGHT_HALF)), light))]
    eye, target = (0.0, 2.2, 1.6), (0.0, 0.0, 0.0)
    cam = g.camera("camera", 45.0)
    kids.append(g.node(name="camera", camera=cam, translation=list(eye),
                       rotation=quat_look_at(eye, target)))
    return g.finish(kids)


def dof_focus_distance():
    """Distance from the camera to the middle box's centre along the view axis."""
    eye, target = np.asarray(DOF_CAMERA_POS), np.asarray(DOF_CAMERA_TARGET)
    fwd = (target - eye) / np.linalg.norm(target - eye)
    return float(np.dot(np.asarray(DOF_BOXES[1][0]) - eye, fwd))


def build_dof():
    """Depth-of-field scene: every box and the floor get light from the ceiling light and from
    the lit floor and walls, so both direct and indirect light matter everywhere in view."""
    g = GltfBuilder()
    tex = g.texture_png("checker_256_16x16", png_rgb8(checker_image()))
    floor = g.material("floor_checker", (1.0, 1.0, 1.0), base_tex=tex)
    back = lambert(g, "back_wall", DOF_WALL_BACK)
    left = lambert(g, "left_wall", DOF_WALL_LEFT)
    right = lambert(g, "right_wall", DOF_WALL_RIGHT)
    light = g.material("light", (0.0, 0.0, 0.0), DOF_LIGHT_RADIANCE)
    h, top = DOF_HALF, DOF_HEIGHT
    kids = [g.node(name="floor", mesh=baked_mesh(g, "floor", floor_quad(h), floor, uv=quad_uv())),
            g.node(name="back_wall", mesh=baked_mesh(
                g, "back_wall", quad((0, top / 2, -h), (h, 0, 0), (0, top / 2, 0)), back)),
            g.node(name="ceiling", mesh=baked_mesh(
                g, "ceiling", quad((0, top, 0), (h, 0, 0), (0, 0, h)), back)),
            g.node(name="left_wall", mesh=baked_mesh(
                g, "left_wall", quad((-h, top / 2, 0), (0, top / 2, 0), (0, 0, h)), left)),
            g.node(name="right_wall", mesh=baked_mesh(
                g, "right_wall", quad((h, top / 2, 0), (0, 0, h), (0, top / 2, 0)), right))]
    lh = DOF_LIGHT_HALF
    kids.append(g.node(name="light", mesh=baked_mesh(
        g, "light", quad(DOF_LIGHT_CENTER, (lh, 0, 0), (0, 0, lh)), light)))
    for name, (c, hs, rot, rgb) in zip(("near_box", "focus_box", "far_box"), DOF_BOXES):
        m = g.mesh(name, g.geometry(*box([-x for x in hs], hs), UNSIGNED_SHORT), lambert(g, name, rgb))
        kids.append(g.node(name=name, mesh=m, translation=list(c), rotation=quat_axis_angle((0, 1, 0), rot)))
    cam = g.camera("camera", DOF_YFOV_DEG)
    kids.append(g.node(name="camera", camera=cam, translation=list(DOF_CAMERA_POS),
                       rotation=quat_look_at(DOF_CAMERA_POS, DOF_CAMERA_TARGET)))
    return g.finish(kids)


def check(doc):
    """Self-test: every triangle's CCW normal agrees with the NORMAL attribute."""
    blob = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])

    def read(ai):
        a = doc["accessors"][ai]
        v = doc["bufferViews"][a["bufferView"]]
        dt = {FLOAT: "<f4", UNSIGNED_SHORT: "<u2", UNSIGNED_INT: "<u4"}[a["componentType"]]
        n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3}[a["type"]]
        arr = np.frombuffer(blob, dtype=dt, count=a["count"] * n, offset=v["byteOffset"])
        return arr.reshape(a["count"], n) if n > 1 else arr
    for m in doc["meshes"]:
        for p in m["primitives"]:
            pos = read(p["attributes"]["POSITION"]).astype(np.float64)
            idx = read(p["indices"]).reshape(-1, 3)
            fn = np.cross(pos[idx[:, 1]] - pos[idx[:, 0]], pos[idx[:, 2]] - pos[idx[:, 0]])
            assert np.all(np.linalg.norm(fn, axis=1) > 0), m["name"]
            if "NORMAL" in p["attributes"]:
                nrm = read(p["attributes"]["NORMAL"])
                assert np.all(np.einsum("ij,ij->i", fn, nrm[idx[:, 0]]) > 0), m["name"]
            if "TEXCOORD_0" in p["attributes"]:
                uv = read(p["attributes"]["TEXCOORD_0"])
                assert uv.shape == (pos.shape[0], 2) and uv.min() >= 0 and uv.max() <= 1, m["name"]
    # embedded PNGs decode, and the checker has exactly its two linear albedos
    for im in doc.get("images", []):
        head, data = im["uri"].split(",", 1)
        assert head == "data:image/png;base64", im["name"]
        img = png_decode_rgb8(base64.b64decode(data))
        if im["name"].startswith("tt_"):
            assert np.array_equal(img, tt_image())
        if im["name"].startswith("checker"):
            assert img.shape == (CHECKER_TEX_SIZE, CHECKER_TEX_SIZE, 3)
            assert np.array_equal(img, checker_image())
            lin = srgb_decode(img[:, :, 0])
            s = CHECKER_TEX_SIZE // CHECKER_SQUARES
            assert abs(lin[0, 0] - CHECKER_BRIGHT) < 2e-3 and abs(lin[0, s] - CHECKER_DARK) < 2e-3
            assert abs(lin[s - 1, s - 1] - CHECKER_BRIGHT) < 2e-3 and abs(lin[s, 0] - CHECKER_DARK) < 2e-3
            assert sorted(np.unique(img).tolist()) == sorted(srgb_encode([CHECKER_DARK, CHECKER_BRIGHT]).tolist())
    # camera rotations are unit quaternions
    for nd in doc["nodes"]:
        if "rotation" in nd:
            assert abs(np.linalg.norm(nd["rotation"]) - 1.0) < 1e-9, nd["name"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--out-dir", default=os.path.join(here, "..", "assets"))
    ap.add_argument("--only", help="comma-separated file names to write (default: all)")
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    scenes = (("cornell.gltf", build_cornell), ("furnace.gltf", build_furnace),
                     ("checker.gltf", build_checker), ("glossy.gltf", build_glossy),
                     ("thin_shelf.gltf", build_thin_shelf),
                     ("point_light.gltf", build_point_light), ("spot_light.gltf", build_spot_light),
                     ("sun_light.gltf", build_sun_light), ("env_sun.gltf", build_env_sun),
                     ("glass.gltf", build_glass), ("tex_transform.gltf", build_tex_transform),
                     ("motion_blur.gltf", build_motion_blur), ("dof.gltf", build_dof))
    names = [n for n, _ in scenes] + ["env_sun.hdr", "env_sun.exr"]
    only = set(args.only.split(",")) if args.only else set(names)
    if only - set(names):
        ap.error(f"--only: no asset named {', '.join(sorted(only - set(names)))}")
    for name, fn in scenes:
        if name not in only:
            continue
        doc = fn()
        check(doc)
        path = os.path.join(args.out_dir, name)
        with open(path, "w", encoding="utf-8") as f:
            json.dump(doc, f, indent=1)
            f.write("\n")
        ntri = 0
        for m in doc["meshes"]:
            for p in m["primitives"]:
                ntri += doc["accessors"][p["indices"]]["count"] // 3
        print(f"wrote {os.path.normpath(path)}: {len(doc['nodes'])} nodes, "
              f"{len(doc['meshes'])} meshes ({ntri} triangles in mesh data), "
              f"{doc['buffers'][0]['byteLength']} buffer bytes")
    hdr, exr, lin = env_images()
    assert np.array_equal(rgbe_decode(hdr_decode(hdr)).astype(np.float32), lin)
    assert np.array_equal(exr_decode(exr, ENV_W, ENV_H), lin)
    for name, data in (("env_sun.hdr", hdr), ("env_sun.exr", exr)):
        if name not in only:
            continue
        path = os.path.join(args.out_dir, name)
        with open(path, "wb") as f:
            f.write(data)
        print(f"wrote {os.path.normpath(path)}: {ENV_W}x{ENV_H} equirect, {len(data)} bytes")


if __name__ == "__main__":
    assert struct.pack("<I", 1) == np.array([1], dtype="<u4").tobytes()
    main()
