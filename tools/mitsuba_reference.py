#!/usr/bin/env python3
"""Render a Mitsuba 3 reference image of an rfpt glTF test scene.

    python3 tools/mitsuba_reference.py SCENE.gltf --size 64x64 \
        --spp-per-pass N --passes K --out PREFIX [--scale S] \
        [--aperture-radius R --focus-distance D]
        [--shutter OPEN,CLOSE --shutter-times M]

Writes
    PREFIX.exr      per-pixel mean over the K passes (RGB float32)
    PREFIX_var.exr  per-pixel variance OF THE MEAN: sample variance across the
                    K passes (ddof=1) divided by K (RGB float32)
    PREFIX.json     metadata (scene, size, spp, passes, version, seconds, ...)

EXR rows are stored top row of the image first (standard EXR / Mitsuba order).

The glTF is read by a minimal numpy reader (not Mitsuba's own importer) that
supports exactly what tools/make_assets.py writes: node hierarchy (matrix or
TRS, world = parent * child), triangle primitives with POSITION, optional
NORMAL and optional indices; materials are treated as Lambertian
(baseColorFactor -> `diffuse` reflectance) plus emission
emissiveFactor * KHR_materials_emissive_strength.emissiveStrength -> `area`
emitter.  Both Mitsuba's diffuse BSDF and area emitter are one-sided: they
act on the front side only, which is the CCW side (and the NORMAL side).
Without NORMAL the mesh is rendered with flat face normals.

With --aperture-radius R > 0 the camera is Mitsuba's `thinlens` sensor
(aperture_radius = R, focus_distance = D: the distance along the view axis to
the plane in focus) with the same fov, fov_axis, clip planes and to_world as
the pinhole `perspective` sensor it replaces; this is rfpt's thin lens
(lens_radius, focus_distance).  R and D are in the units of the rendered scene,
i.e. after --scale (they are passed to Mitsuba as given, not scaled).

With --shutter OPEN,CLOSE the image is motion-blurred: the mean of Mitsuba
stills over the shutter, the file's animations (glTF 2.0 section 3.11, samplers
as its Appendix C says: STEP, LINEAR with slerp along the shorter arc for
rotations, CUBICSPLINE Hermite; before the first key the first value, after the
last the last) evaluated here in double precision, apart from rfpt's code.  Each
pass renders M stills (--shutter-times) at jittered stratified times, one per
M-th of the shutter, with --spp-per-pass spp each, and averages them; the
variance of the mean is then the sample variance across passes / passes, as
without a shutter.  Animated cameras move with their nodes.

Requires: pip install mitsuba numpy   (tested with mitsuba 3.9.1)
"""

import argparse
import base64
import json
import math
import os
import struct
import sys
import tempfile
import time

import numpy as np

COMPONENT_DTYPES = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2",
                    5125: "<u4", 5126: "<f4"}
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


# ---------------------------------------------------------------------------
# minimal glTF reader
# ---------------------------------------------------------------------------
class Gltf:
    def __init__(self, path):
        self.path = path
        with open(path, "r", encoding="utf-8") as f:
            self.doc = json.load(f)
        self.buffers = []
        for b in self.doc.get("buffers", []):
            uri = b["uri"]
            if uri.startswith("data:"):
                data = base64.b64decode(uri.split(",", 1)[1])
            else:
                with open(os.path.join(os.path.dirname(path), uri), "rb") as f:
                    data = f.read()
            self.buffers.append(data)

    def accessor(self, index):
        acc = self.doc["accessors"][index]
        if "sparse" in acc:
            raise NotImplementedError("sparse accessors are not supported")
        ncomp = TYPE_SIZES[acc["type"]]
        dt = np.dtype(COMPONENT_DTYPES[acc["componentType"]])
        count = acc["count"]
        if "bufferView" not in acc:
            return np.zeros((count, ncomp), dtype=dt)
        view = self.doc["bufferViews"][acc["bufferView"]]
        data = self.buffers[view["buffer"]]
        off = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        elem = dt.itemsize * ncomp
        stride = view.get("byteStride", elem)
        if stride == elem:
            arr = np.frombuffer(data, dtype=dt, count=count * ncomp, offset=off)
        else:
            rows = [np.frombuffer(data, dtype=dt, count=ncomp, offset=off + i * stride)
                    for i in range(count)]
            arr = np.concatenate(rows) if rows else np.zeros(0, dtype=dt)
        return arr.reshape(count, ncomp)

    @staticmethod
    def local_matrix(node):
        if "matrix" in node:
            return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T
        t = np.array(node.get("translation", [0, 0, 0]), dtype=np.float64)
        x, y, z, w = node.get("rotation", [0, 0, 0, 1])
        n = math.sqrt(x * x + y * y + z * z + w * w)
        x, y, z, w = x / n, y / n, z / n, w / n
        r = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])
        s = np.array(node.get("scale", [1, 1, 1]), dtype=np.float64)
        m = np.eye(4)
        m[:3, :3] = r * s[None, :]      # R * S
        m[:3, 3] = t                    # T * R * S
        return m

    def instances(self, root_matrix):
        """Yields (node_index, node, world_matrix) for the default scene."""
        scene = self.doc["scenes"][self.doc.get("scene", 0)]
        stack = [(n, root_matrix) for n in reversed(scene["nodes"])]
        while stack:
            ni, parent = stack.pop()
            node = self.doc["nodes"][ni]
            world = parent @ self.local_matrix(node)
            yield ni, node, world
            for c in reversed(node.get("children", [])):
                stack.append((c, world))


# ---------------------------------------------------------------------------
# glTF animation (spec 3.11, Appendix C), for motion-blurred references
# ---------------------------------------------------------------------------
def _slerp(q0, q1, u):
    d = float(np.dot(q0, q1))
    if d < 0.0:                       # the shorter arc
        q1, d = -q1, -d
    if d > 1.0 - 1e-12:
        q = (1.0 - u) * q0 + u * q1
    else:
        a = math.acos(min(1.0, d))
        q = (math.sin(a * (1.0 - u)) * q0 + math.sin(a * u) * q1) / math.sin(a)
    return q / np.linalg.norm(q)


def sample_channel(times, values, interpolation, rotation, t):
    """The value of one sampler at time t; values: (keys, n), CUBICSPLINE
    (3 * keys, n) as in-tangent, value, out-tangent per key."""
    cubic = interpolation == "CUBICSPLINE"
    def v(k):
        return values[3 * k + 1] if cubic else values[k]
    n = len(times)
    if t <= times[0]:
        out = v(0)
    elif t >= times[-1]:
        out = v(n - 1)
    else:
        k = int(np.searchsorted(times, t, side="right")) - 1
        td = times[k + 1] - times[k]
        u = (t - times[k]) / td
        if interpolation == "STEP":
            out = v(k)
        elif interpolation == "LINEAR":
            out = _slerp(v(k), v(k + 1), u) if rotation else (1 - u) * v(k) + u * v(k + 1)
        elif cubic:
            b_k, a_k1 = values[3 * k + 2], values[3 * (k + 1)]
            u2, u3 = u * u, u * u * u
            out = ((2 * u3 - 3 * u2 + 1) * v(k) + td * (u3 - 2 * u2 + u) * b_k
                   + (-2 * u3 + 3 * u2) * v(k + 1) + td * (u3 - u2) * a_k1)
        else:
            raise SystemExit(f"unknown interpolation {interpolation}")
    out = np.asarray(out, dtype=np.float64)
    if rotation:
        out = out / np.linalg.norm(out)
    return out


def posed(gltf, t):
    """A copy of `gltf` whose animated nodes carry their TRS at time t (every
    animation plays; where two write one property the later one wins)."""
    import copy
    g = copy.copy(gltf)
    g.doc = dict(gltf.doc)
    g.doc["nodes"] = copy.deepcopy(gltf.doc["nodes"])
    for anim in gltf.doc.get("animations", []):
        for ch in anim["channels"]:
            path = ch["target"]["path"]
            if path == "weights":
                raise SystemExit("morph-target weights are not supported here")
            smp = anim["samplers"][ch["sampler"]]
            times = gltf.accessor(smp["input"]).reshape(-1).astype(np.float64)
            values = gltf.accessor(smp["output"]).astype(np.float64)
            val = sample_channel(times, values, smp.get("interpolation", "LINEAR"),
                                 path == "rotation", t)
            node = g.doc["nodes"][ch["target"]["node"]]
            if "matrix" in node:
                raise SystemExit("an animated node with a matrix is not glTF")
            node[path] = [float(x) for x in val]
    return g


GL_NEAREST = 9728
GL_WRAP = {10497: "repeat", 33071: "clamp", 33648: "mirror"}


def srgb_to_linear(b):
    s = np.asarray(b, dtype=np.float64) / 255.0
    return np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)


def texture_transform_matrix(ext):
    """KHR_texture_transform as a 3x3 row-major matrix acting on (u, v, 1):
    M = T(offset) * R(rotation) * S(scale) with the rotation the Khronos sample model
    TextureTransformTest checks (its arrows point at the green markers only with it), and
    rfpt's engine/scene/gltf_materials.cpp:
    u' = c*su*u + s*sv*v + ou,  v' = -s*su*u + c*sv*v + ov.
    The GLSL listing in the extension's README has the transpose (KhronosGroup/glTF#1563)."""
    ox, oy = ext.get("offset", [0.0, 0.0])
    r = float(ext.get("rotation", 0.0))
    sx, sy = ext.get("scale", [1.0, 1.0])
    c, s = math.cos(r), math.sin(r)
    t = np.array([[1, 0, ox], [0, 1, oy], [0, 0, 1]], dtype=np.float64)
    rot = np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]], dtype=np.float64)
    sc = np.diag([sx, sy, 1.0])
    return t @ rot @ sc


def decode_image(gltf, image_index, tmpdir):
    """The glTF image as (H, W, C) uint8, row 0 = top of the image (Mitsuba's
    own PNG reader; data URIs and files)."""
    import mitsuba as mi
    im = gltf.doc["images"][image_index]
    if "uri" in im and im["uri"].startswith("data:"):
        data = base64.b64decode(im["uri"].split(",", 1)[1])
    elif "uri" in im:
        with open(os.path.join(os.path.dirname(gltf.path), im["uri"]), "rb") as f:
            data = f.read()
    else:
        view = gltf.doc["bufferViews"][im["bufferView"]]
        buf = gltf.buffers[view["buffer"]]
        off = view.get("byteOffset", 0)
        data = buf[off:off + view["byteLength"]]
    ext = ".png" if data[:4] == b"\x89PNG" else ".jpg"
    fn = os.path.join(tmpdir, f"image{image_index}{ext}")
    with open(fn, "wb") as f:
        f.write(data)
    arr = np.array(mi.Bitmap(fn))
    if arr.ndim == 2:
        arr = arr[:, :, None]
    assert arr.dtype == np.uint8, "8-bit images only"
    return arr


def base_color_texture(gltf, info, factor, tmpdir, warn):
    """Mitsuba `bitmap` for a baseColorTexture textureInfo: sRGB decoded
    exactly (IEC 61966-2-1) into linear float32, times baseColorFactor, raw;
    uv exactly as glTF's (the PLY carries TEXCOORD_0 unflipped: both Mitsuba's
    bitmap and glTF put uv (0,0) at the image's top-left texel), NEAREST or
    bilinear and the wrap mode from the sampler, KHR_texture_transform as
    `to_uv`."""
    import mitsuba as mi
    doc = gltf.doc
    tex = doc["textures"][info["index"]]
    if info.get("texCoord", 0) != 0:
        warn.append("baseColorTexture texCoord != 0 not supported; using TEXCOORD_0")
    img = decode_image(gltf, tex["source"], tmpdir)
    lin = srgb_to_linear(img[:, :, :3]) * np.asarray(factor[:3], dtype=np.float64)[None, None, :]
    samp = doc["samplers"][tex["sampler"]] if "sampler" in tex else {}
    nearest = samp.get("magFilter") == GL_NEAREST
    ws, wt = samp.get("wrapS", 10497), samp.get("wrapT", 10497)
    if ws != wt:
        warn.append("wrapS != wrapT: using wrapS for both")
    d = {"type": "bitmap", "bitmap": mi.Bitmap(np.ascontiguousarray(lin, dtype=np.float32)),
         "raw": True, "filter_type": "nearest" if nearest else "bilinear",
         "wrap_mode": GL_WRAP.get(ws, "repeat")}
    tt = info.get("extensions", {}).get("KHR_texture_transform")
    if tt is not None:
        if "texCoord" in tt and tt["texCoord"] != 0:
            warn.append("KHR_texture_transform texCoord override not supported")
        d["to_uv"] = mi.ScalarAffineTransform3f(mi.ScalarMatrix3f(
            texture_transform_matrix(tt).tolist()))
    return d


def material_params(gltf, mi_index, tmpdir):
    """(bsdf dict, radiance rgb or None, interior medium dict or None,
    needs_uv, warnings) for a material index.

    Opaque materials: Lambertian `diffuse` (reflectance baseColorFactor, or
    the baseColorTexture times the factor).  Transmissive materials
    (KHR_materials_transmission factor > 0): `dielectric` (roughness 0) or
    `roughdielectric` (GGX, alpha = roughness^2), int_ior = KHR_materials_ior
    (default 1.5), ext_ior 1, specular_transmittance = baseColorFactor; the
    Fresnel term is Mitsuba's exact dielectric one.  KHR_materials_volume with
    thicknessFactor > 0 and a finite attenuationDistance: an interior
    `homogeneous` medium, sigma_t = -ln(attenuationColor) / attenuationDistance,
    albedo 0 (pure Beer-Lambert absorption).  thicknessFactor 0: thin-walled,
    `thindielectric` (a warning: rfpt's thin-walled model is not Mitsuba's)."""
    import mitsuba as mi
    warn = []
    if mi_index is None:
        warn.append("primitive without material: using white Lambertian")
        return ({"type": "diffuse", "reflectance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}},
                None, None, False, warn)
    doc = gltf.doc
    m = doc["materials"][mi_index]
    name = m.get("name", mi_index)
    pbr = m.get("pbrMetallicRoughness", {})
    base = [float(c) for c in pbr.get("baseColorFactor", [1, 1, 1, 1])[:3]]
    ext = m.get("extensions", {})
    strength = ext.get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
    ef = m.get("emissiveFactor", [0, 0, 0])
    rad = [float(c) * float(strength) for c in ef]
    if max(rad) <= 0.0:
        rad = None
    if "emissiveTexture" in m:
        warn.append(f"material {name}: emissiveTexture ignored")
    for k in ("normalTexture", "occlusionTexture"):
        if k in m:
            warn.append(f"material {name}: {k} ignored")
    if "metallicRoughnessTexture" in pbr:
        warn.append(f"material {name}: metallicRoughnessTexture ignored")
    transmission = ext.get("KHR_materials_transmission", {}).get("transmissionFactor", 0.0)
    medium = None
    needs_uv = False
    if transmission > 0.0:
        if transmission < 1.0:
            warn.append(f"material {name}: transmissionFactor {transmission} < 1 rendered as 1")
        if "baseColorTexture" in pbr:
            warn.append(f"material {name}: baseColorTexture of a transmissive material ignored")
        ior = float(ext.get("KHR_materials_ior", {}).get("ior", 1.5))
        rough = float(pbr.get("roughnessFactor", 1.0))
        vol = ext.get("KHR_materials_volume")
        thick = float(vol.get("thicknessFactor", 0.0)) if vol else 0.0
        if "KHR_materials_specular" in ext:
            warn.append(f"material {name}: KHR_materials_specular of a dielectric ignored")
        if thick <= 0.0:
            warn.append(f"material {name}: thin-walled transmission approximated by thindielectric")
            bsdf = {"type": "thindielectric", "int_ior": ior, "ext_ior": 1.0}
        elif rough <= 0.0:
            bsdf = {"type": "dielectric", "int_ior": ior, "ext_ior": 1.0}
        else:
            bsdf = {"type": "roughdielectric", "distribution": "ggx", "alpha": rough * rough,
                    "int_ior": ior, "ext_ior": 1.0}
        bsdf["specular_transmittance"] = {"type": "rgb", "value": base}
        if thick > 0.0 and vol and "attenuationDistance" in vol:
            color = np.asarray(vol.get("attenuationColor", [1, 1, 1]), dtype=np.float64)
            dist = float(vol["attenuationDistance"])
            sigma = -np.log(np.maximum(color, 1e-30)) / dist
            smax = float(sigma.max())
            if smax > 0.0:
                # Mitsuba checks an rgb value as a reflectance (<= 1): normalised, times scale.
                medium = {"type": "homogeneous",
                          "albedo": {"type": "rgb", "value": [0.0, 0.0, 0.0]},
                          "sigma_t": {"type": "rgb", "value": [float(x / smax) for x in sigma]},
                          "scale": smax}
        return bsdf, rad, medium, needs_uv, warn
    if pbr.get("metallicFactor", 1.0) != 0.0:
        warn.append(f"material {name}: metallicFactor != 0 ignored")
    if ext.get("KHR_materials_specular", {}).get("specularFactor", 1.0) != 0.0:
        warn.append(f"material {name}: specular lobe ignored (rendered as pure Lambertian)")
    if "baseColorTexture" in pbr:
        refl = base_color_texture(gltf, pbr["baseColorTexture"], base, tmpdir, warn)
        needs_uv = True
    else:
        refl = {"type": "rgb", "value": base}
    return {"type": "diffuse", "reflectance": refl}, rad, medium, needs_uv, warn


def punctual_light(doc, node, world, scale, warnings):
    """Mitsuba emitter dict for a node's KHR_lights_punctual light, or None.
    Intensity is used numerically (W/sr for point/spot, W/m^2 for
    directional), times color; the light points along the node's local -Z."""
    li = node.get("extensions", {}).get("KHR_lights_punctual", {}).get("light")
    if li is None:
        return None
    import mitsuba as mi
    lt = doc["extensions"]["KHR_lights_punctual"]["lights"][li]
    col = np.asarray(lt.get("color", [1, 1, 1]), dtype=np.float64) * float(lt.get("intensity", 1.0))
    rgb = {"type": "rgb", "value": [float(c) for c in col]}
    pos = world[:3, 3]
    d = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
    d /= np.linalg.norm(d)
    if "range" in lt:
        warnings.append(f"light {lt.get('name', li)}: range ignored (Mitsuba has none)")
    kind = lt["type"]
    if kind == "point":
        return {"type": "point", "position": [float(x) for x in pos], "intensity": rgb}
    if kind == "directional":
        return {"type": "directional", "direction": [float(x) for x in d], "irradiance": rgb}
    if kind == "spot":
        sp = lt.get("spot", {})
        inner = float(sp.get("innerConeAngle", 0.0))
        outer = float(sp.get("outerConeAngle", math.pi / 4))
        if outer - inner > 0.01:
            warnings.append(f"light {lt.get('name', li)}: Mitsuba's spot falloff is linear in angle, "
                            "glTF's is a squared smoothstep in cos: they agree only for inner ~ outer")
        up = np.array([0.0, 1.0, 0.0]) if abs(d[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        return {"type": "spot", "intensity": rgb,
                "cutoff_angle": math.degrees(outer), "beam_width": math.degrees(inner),
                "to_world": mi.ScalarTransform4f().look_at(
                    origin=[float(x) for x in pos], target=[float(x) for x in pos + d],
                    up=[float(x) for x in up])}
    warnings.append(f"light {lt.get('name', li)}: unknown type {kind} skipped")
    return None


def env_for_mitsuba(img, k):
    """rfpt's equirect (H, W, 3) -- piecewise constant per texel, texel (j, i)
    covering v in [j, j+1] / H and u in [i, i+1] / W -- as the bitmap that
    Mitsuba 3.9's `envmap` (bilinear, texel-centred in u, row j' at
    v = j' / (H' - 1), no nearest option) reproduces up to bands of 1/k texel
    around each texel edge: W' = k W columns (column i' = texel i' // k, so
    the bilinear ramps are centred on the edges), H' = k H + 1 rows at
    v = j' / (k H), each the box average of rfpt's rows over [v - 1/(2kH),
    v + 1/(2kH)] (half and half on an edge row).  The integral over each
    texel is kept, so the light the scene receives agrees to second order."""
    img = np.asarray(img, dtype=np.float64)
    h, w, _ = img.shape
    cols = np.repeat(img, k, axis=1)                       # (h, k w)
    rows = np.empty((k * h + 1, k * w, 3), dtype=np.float64)
    for jp in range(k * h + 1):
        r, rem = divmod(jp, k)
        if rem == 0 and 0 < r < h:
            rows[jp] = 0.5 * (cols[r - 1] + cols[r])
        else:
            rows[jp] = cols[min(r, h - 1)]
    return rows.astype(np.float32)


def write_ply(path, pos, nrm, tri, uv=None):
    """Binary PLY; uv (glTF TEXCOORD_0) as properties u, v, unflipped (Mitsuba's
    PLY loader does not flip v unless flip_tex_coords is set)."""
    with open(path, "wb") as f:
        hdr = ["ply", "format binary_little_endian 1.0",
               f"element vertex {len(pos)}",
               "property float x", "property float y", "property float z"]
        if nrm is not None:
            hdr += ["property float nx", "property float ny", "property float nz"]
        if uv is not None:
            hdr += ["property float u", "property float v"]
        hdr += [f"element face {len(tri)}", "property list uchar int vertex_indices",
                "end_header"]
        f.write(("\n".join(hdr) + "\n").encode("ascii"))
        v = pos if nrm is None else np.concatenate([pos, nrm], axis=1)
        if uv is not None:
            v = np.concatenate([v, uv], axis=1)
        f.write(np.ascontiguousarray(v, dtype="<f4").tobytes())
        rec = np.zeros(len(tri), dtype=[("n", "u1"), ("i", "<i4", (3,))])
        rec["n"] = 3
        rec["i"] = tri
        f.write(rec.tobytes())


def build_scene_dict(gltf, tmpdir, width, height, spp, scale, max_depth, rr_depth, env=None,
                     lens=None):
    """env: None or a dict with 'image' (H, W, 3 float) or 'color' (rgb), plus
    'strength', 'rotate' (deg about +Y), 'upsample' (k of env_for_mitsuba).
    lens: None (pinhole) or a dict with 'aperture_radius' (> 0) and
    'focus_distance', in the rendered scene's units (after `scale`)."""
    import mitsuba as mi
    doc = gltf.doc
    root = np.diag([scale, scale, scale, 1.0])
    scene = {"type": "scene"}
    camera = None
    warnings = []
    nshape = 0
    ntris = 0
    nlights = 0
    media = False
    for ni, node, world in gltf.instances(root):
        if "camera" in node and camera is None:
            camera = (ni, node, world)
        em = punctual_light(doc, node, world, scale, warnings)
        if em is not None:
            scene[f"light{nlights:02d}_n{ni}"] = em
            nlights += 1
        if "mesh" not in node:
            continue
        mesh = doc["meshes"][node["mesh"]]
        lin = world[:3, :3]
        nmat = np.linalg.inv(lin).T
        flip = np.linalg.det(lin) < 0     # glTF: negative determinant flips winding
        for pi, prim in enumerate(mesh["primitives"]):
            if prim.get("mode", 4) != 4:
                warnings.append(f"mesh {mesh.get('name')} primitive {pi}: mode != 4 skipped")
                continue
            pos = gltf.accessor(prim["attributes"]["POSITION"]).astype(np.float64)
            pos = pos @ lin.T + world[:3, 3]
            nrm = None
            if "NORMAL" in prim["attributes"]:
                nrm = gltf.accessor(prim["attributes"]["NORMAL"]).astype(np.float64) @ nmat.T
                nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
            if "indices" in prim:
                idx = gltf.accessor(prim["indices"]).reshape(-1).astype(np.int64)
            else:
                idx = np.arange(len(pos), dtype=np.int64)
            tri = idx.reshape(-1, 3)
            if flip:
                tri = tri[:, ::-1]
            bsdf, rad, medium, needs_uv, w = material_params(gltf, prim.get("material"), tmpdir)
            warnings += w
            uv = None
            if needs_uv:
                if "TEXCOORD_0" not in prim["attributes"]:
                    raise SystemExit(f"mesh {mesh.get('name')}: textured material without TEXCOORD_0")
                uv = gltf.accessor(prim["attributes"]["TEXCOORD_0"]).astype(np.float64)
            fn = os.path.join(tmpdir, f"shape{nshape:04d}.ply")
            write_ply(fn, pos, nrm, tri, uv)
            shape = {"type": "ply", "filename": fn,
                     "face_normals": nrm is None,
                     "bsdf": bsdf}
            if medium is not None:
                shape["interior"] = medium
                media = True
            if rad is not None:
                shape["emitter"] = {"type": "area",
                                    "radiance": {"type": "rgb", "value": rad}}
            name = f"n{ni}_{node.get('name', 'node')}_p{pi}"
            scene[name.replace(" ", "_")] = shape
            nshape += 1
            ntris += len(tri)
    if camera is None:
        raise SystemExit("scene has no camera node")
    ni, node, world = camera
    cam = doc["cameras"][node["camera"]]
    if cam.get("type") != "perspective":
        raise SystemExit("only perspective cameras are supported")
    persp = cam["perspective"]
    origin = world[:3, 3]
    fwd = -world[:3, 2] / np.linalg.norm(world[:3, 2])
    up = world[:3, 1] / np.linalg.norm(world[:3, 1])
    if "aspectRatio" in persp and abs(persp["aspectRatio"] - width / height) > 1e-6:
        warnings.append("camera aspectRatio differs from --size; using --size")
    # near/far clip follow the scene scale (camera distances scale with it)
    cam_scale = float(np.linalg.norm(world[:3, 2]))
    sensor = {
        "type": "perspective",
        "fov_axis": "y",
        "fov": math.degrees(persp["yfov"]),
        "near_clip": float(persp.get("znear", 0.01)) * cam_scale,
        "far_clip": float(persp.get("zfar", 1e4)) * cam_scale,
        "to_world": mi.ScalarTransform4f().look_at(
            origin=[float(x) for x in origin],
            target=[float(x) for x in origin + fwd],
            up=[float(x) for x in up]),
        "sampler": {"type": "independent", "sample_count": spp},
        "film": {"type": "hdrfilm", "width": width, "height": height,
                 "rfilter": {"type": "box"},
                 "pixel_format": "rgb", "component_format": "float32"},
    }
    if lens is not None:
        sensor = dict(sensor, type="thinlens",
                      aperture_radius=float(lens["aperture_radius"]),
                      focus_distance=float(lens["focus_distance"]))
    scene["sensor"] = sensor
    env_info = None
    if env is not None:
        to_world = mi.ScalarTransform4f().rotate([0.0, 1.0, 0.0], float(env.get("rotate", 0.0)))
        if "color" in env:
            scene["environment"] = {"type": "constant", "radiance": {
                "type": "rgb", "value": [float(c) * float(env.get("strength", 1.0))
                                         for c in env["color"]]}}
            env_info = {"type": "constant", "color": list(env["color"])}
        else:
            k = int(env.get("upsample", 16))
            env_bitmap = env_for_mitsuba(env["image"], k)
            scene["environment"] = {"type": "envmap", "bitmap": mi.Bitmap(env_bitmap),
                                    "scale": float(env.get("strength", 1.0)),
                                    "to_world": to_world}
            env_info = {"type": "envmap", "file": env.get("file"), "size": list(env["image"].shape[1::-1]),
                        "upsample": k, "mitsuba_bitmap_size": [int(env_bitmap.shape[1]), int(env_bitmap.shape[0])]}
        env_info.update({"strength": float(env.get("strength", 1.0)),
                         "rotate_deg": float(env.get("rotate", 0.0))})
    integ = "volpath" if media else "path"
    scene["integrator"] = {"type": integ, "max_depth": max_depth,
                           "rr_depth": rr_depth, "hide_emitters": False}
    info = {"camera_node": node.get("name", ni),
            "camera_origin": [float(x) for x in origin],
            "camera_forward": [float(x) for x in fwd],
            "camera_up": [float(x) for x in up],
            "yfov_deg": math.degrees(persp["yfov"]),
            "shapes": nshape, "triangles": ntris, "punctual_lights": nlights,
            "integrator": integ, "environment": env_info}
    return scene, info, warnings


def write_exr(path, img):
    import mitsuba as mi
    bmp = mi.Bitmap(np.ascontiguousarray(img, dtype=np.float32),
                    mi.Bitmap.PixelFormat.RGB)
    bmp.write(path)


def check_conventions():
    """Verifies, with the Mitsuba in use, the conventions the references rely
    on (notes/environment-and-materials-design.md); prints one line per check, True if all hold.

    1. envmap orientation, by rendering: a marked equirect (a coloured block
       at u = 0.5, 0.75, 0.25, 0 on the horizon row, the top rows magenta, the
       bottom rows cyan) seen by 1-degree cameras looking along +Z, -X, +X, -Z,
       +Y, -Y; and with to_world = rotate(+Y, 90 deg), the +Z marker must be
       seen looking along +X (+Z turns toward +X).
    2. envmap texel alignment, by evaluating the emitter: u is texel-centred
       (column i at u = (i + 0.5) / W), v is corner-aligned (row j at
       v = j / (H - 1)), bilinear in both; there is no nearest mode.
    3. bitmap uv: uv (0, 0) is the image's top-left texel (glTF's convention),
       checked by eval and by rendering a PLY quad whose uv are glTF's, and
       to_uv applies M * (u, v, 1).
    4. env_for_mitsuba keeps the irradiance and the integral of rfpt's
       nearest-texel environment (quadrature of Mitsuba's envmap)."""
    import mitsuba as mi
    import drjit as dr
    results = []

    def report(name, cond, detail=""):
        results.append(bool(cond))
        print(f"[{'ok' if cond else 'FAIL'}] {name}{': ' + detail if detail else ''}")

    # 1. orientation
    W, H = 64, 32
    img = np.zeros((H, W, 3), dtype=np.float32)
    marks = [("u=0.50 (centre column)", 0.50, (1, 0, 0), (0, 0, 1), "+Z"),
             ("u=0.75", 0.75, (0, 1, 0), (-1, 0, 0), "-X"),
             ("u=0.25", 0.25, (0, 0, 1), (1, 0, 0), "+X"),
             ("u=0.00", 0.00, (1, 1, 0), (0, 0, -1), "-Z")]
    for _, u, col, _, _ in marks:
        c = int(round(u * W))
        for dc in range(-2, 2):
            img[H // 2 - 2:H // 2 + 2, (c + dc) % W] = col
    img[:3] = (1, 0, 1)
    img[-3:] = (0, 1, 1)

    def look(direction, rotate=0.0):
        d = np.asarray(direction, dtype=np.float64)
        up = [0.0, 0.0, 1.0] if abs(d[1]) > 0.9 else [0.0, 1.0, 0.0]
        sc = mi.load_dict({
            "type": "scene",
            "env": {"type": "envmap", "bitmap": mi.Bitmap(img),
                    "to_world": mi.ScalarTransform4f().rotate([0, 1, 0], rotate)},
            "sensor": {"type": "perspective", "fov": 1.0,
                       "to_world": mi.ScalarTransform4f().look_at(
                           origin=[0, 0, 0], target=[float(x) for x in d], up=up),
                       "film": {"type": "hdrfilm", "width": 4, "height": 4,
                                "rfilter": {"type": "box"}},
                       "sampler": {"type": "independent", "sample_count": 4}},
            "integrator": {"type": "path", "max_depth": 1}})
        return np.array(mi.render(sc)).reshape(-1, np.array(mi.render(sc)).shape[-1])[:, :3].mean(axis=0)

    for name, _, col, d, dname in marks:
        seen = look(d)
        report(f"envmap {name} is seen looking along {dname}", np.allclose(seen, col, atol=1e-3),
               f"saw {np.round(seen, 3).tolist()}")
    seen = look((0, 1, 0))
    report("envmap top rows are seen looking along +Y", np.allclose(seen, (1, 0, 1), atol=1e-3),
           f"saw {np.round(seen, 3).tolist()}")
    seen = look((0, -1, 0))
    report("envmap bottom rows are seen looking along -Y", np.allclose(seen, (0, 1, 1), atol=1e-3),
           f"saw {np.round(seen, 3).tolist()}")
    seen = look((1, 0, 0), rotate=90.0)
    report("to_world rotate(+Y, 90): the u=0.5 (+Z) marker is seen along +X",
           np.allclose(seen, (1, 0, 0), atol=1e-3), f"saw {np.round(seen, 3).tolist()}")

    # 2. texel alignment, by evaluation
    W2, H2 = 16, 8
    ramp = np.zeros((H2, W2, 3), dtype=np.float32)
    ramp[:, :, 0] = np.arange(H2, dtype=np.float32)[:, None]       # R = row
    ramp[:, :, 1] = np.arange(W2, dtype=np.float32)[None, :]       # G = column
    ramp[:, :, 2] = 1.0
    em = mi.load_dict({"type": "envmap", "bitmap": mi.Bitmap(ramp)})

    def ev(u, v):
        phi, theta = 2 * math.pi * u, math.pi * v
        d = [math.sin(theta) * math.sin(phi), math.cos(theta), -math.sin(theta) * math.cos(phi)]
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.wi = mi.Vector3f(-d[0], -d[1], -d[2])
        return np.array(em.eval(si)).reshape(-1)[:3]
    row_at_corner = [float(ev(0.5 / W2 + 0.25, j / (H2 - 1))[0]) for j in (1, 3, 5)]
    row_at_centre = [float(ev(0.5 / W2 + 0.25, (j + 0.5) / H2)[0]) for j in (1, 3, 5)]
    report("envmap rows sit at v = j / (H - 1) (corner-aligned theta)",
           np.allclose(row_at_corner, [1, 3, 5], atol=2e-3),
           f"R at v=j/(H-1): {np.round(row_at_corner, 4).tolist()}, "
           f"at texel centres (j+0.5)/H: {np.round(row_at_centre, 4).tolist()}")
    col_at_centre = [float(ev((i + 0.5) / W2, 0.3)[1]) for i in (2, 7, 11)]
    col_at_edge = float(ev(3.0 / W2, 0.3)[1])
    report("envmap columns sit at u = (i + 0.5) / W (texel-centred phi), bilinear",
           np.allclose(col_at_centre, [2, 7, 11], atol=2e-3) and abs(col_at_edge - 2.5) < 2e-3,
           f"G at centres {np.round(col_at_centre, 4).tolist()}, at the 2|3 edge {col_at_edge:.4f}")

    # 3. bitmap uv
    T = 4
    tex = np.zeros((T, T, 3), dtype=np.float32)
    tex[0, 0] = (1, 0, 0)         # top-left texel red
    tex[0, T - 1] = (0, 1, 0)     # top-right green
    tex[T - 1, 0] = (0, 0, 1)     # bottom-left blue

    def tev(t, u, v):
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.uv = mi.Point2f(u, v)
        return np.array(t.eval(si)).reshape(-1)[:3]
    bt = mi.load_dict({"type": "bitmap", "bitmap": mi.Bitmap(tex), "raw": True,
                       "filter_type": "nearest"})
    report("bitmap uv (0.1, 0.1) is the top-left texel", np.allclose(tev(bt, 0.1, 0.1), (1, 0, 0)))
    report("bitmap uv (0.9, 0.1) is the top-right texel", np.allclose(tev(bt, 0.9, 0.1), (0, 1, 0)))
    report("bitmap uv (0.1, 0.9) is the bottom-left texel", np.allclose(tev(bt, 0.1, 0.9), (0, 0, 1)))
    m = texture_transform_matrix({"offset": [0.5, 0.0], "rotation": 0.0, "scale": [1.0, 1.0]})
    btt = mi.load_dict({"type": "bitmap", "bitmap": mi.Bitmap(tex), "raw": True,
                        "filter_type": "nearest", "wrap_mode": "repeat",
                        "to_uv": mi.ScalarAffineTransform3f(mi.ScalarMatrix3f(m.tolist()))})
    report("to_uv applies M * (u, v, 1) (offset (0.5, 0) moves uv (0.4, 0.1) onto the top-right texel)",
           np.allclose(tev(btt, 0.4, 0.1), (0, 1, 0)))
    # a PLY quad facing the camera with glTF uv: top-left vertex uv (0, 0)
    with tempfile.TemporaryDirectory(prefix="rfpt_mi_chk_") as tmp:
        fn = os.path.join(tmp, "q.ply")
        pos = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float64)
        uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], dtype=np.float64)
        write_ply(fn, pos, None, np.array([[0, 1, 2], [0, 2, 3]]), uv)
        sc = mi.load_dict({
            "type": "scene",
            "q": {"type": "ply", "filename": fn, "face_normals": True,
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "bitmap", "bitmap": mi.Bitmap(tex),
                                                              "raw": True, "filter_type": "nearest"}}},
            "env": {"type": "constant", "radiance": {"type": "rgb", "value": [1, 1, 1]}},
            "sensor": {"type": "perspective", "fov": 30.0,
                       "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 3.7], target=[0, 0, 0],
                                                                  up=[0, 1, 0]),
                       "film": {"type": "hdrfilm", "width": 16, "height": 16, "rfilter": {"type": "box"}},
                       "sampler": {"type": "independent", "sample_count": 16}},
            "integrator": {"type": "path", "max_depth": 2}})
        im = np.array(mi.render(sc))[:, :, :3]
        tl, tr, bl = im[2, 2], im[2, 13], im[13, 2]
        report("a rendered PLY quad with glTF uv shows the texture upright (top-left red, "
               "top-right green, bottom-left blue)",
               tl[0] > 0.5 and tl[1] < 0.05 and tr[1] > 0.5 and tr[0] < 0.05 and bl[2] > 0.5 and bl[0] < 0.05,
               f"TL {np.round(tl, 3).tolist()} TR {np.round(tr, 3).tolist()} BL {np.round(bl, 3).tolist()}")
    # 4. the nearest-texel emulation (env_for_mitsuba) keeps what the scene receives: the
    #    irradiance on an upward plane and the integral of L over the sphere, by quadrature
    #    of Mitsuba's envmap, against the analytic per-texel sums of rfpt's nearest texels.
    rng = np.random.default_rng(7)
    We, He = 32, 16
    e = rng.uniform(0.1, 1.0, size=(He, We, 3))
    e[4:6, 9:11] = 200.0                                  # a small bright sun
    th = np.arange(He + 1) * math.pi / He
    up_w = 0.5 * (np.sin(np.minimum(th[1:], math.pi / 2)) ** 2
                  - np.sin(np.minimum(th[:-1], math.pi / 2)) ** 2)
    all_w = np.cos(th[:-1]) - np.cos(th[1:])
    e_up = (e * up_w[:, None, None]).sum(axis=(0, 1)) * 2 * math.pi / We
    e_all = (e * all_w[:, None, None]).sum(axis=(0, 1)) * 2 * math.pi / We
    nt, nph = 1024, 2048
    t = (np.arange(nt) + 0.5) / nt * math.pi
    ph = (np.arange(nph) + 0.5) / nph * 2 * math.pi
    tt, pp = np.meshgrid(t, ph, indexing="ij")
    d = np.stack([np.sin(tt) * np.sin(pp), np.cos(tt), -np.sin(tt) * np.cos(pp)], -1).reshape(-1, 3)
    dw = (math.pi / nt) * (2 * math.pi / nph) * np.sin(tt).reshape(-1)
    cos_up = np.maximum(np.cos(tt).reshape(-1), 0.0)
    for k in (1, 16):
        bmp = e.astype(np.float32) if k == 1 else env_for_mitsuba(e, k)
        em2 = mi.load_dict({"type": "envmap", "bitmap": mi.Bitmap(bmp)})
        si = dr.zeros(mi.SurfaceInteraction3f, d.shape[0])
        si.wi = mi.Vector3f(-d[:, 0], -d[:, 1], -d[:, 2])
        lv = np.array(em2.eval(si))
        lv = lv.T if lv.shape[0] == 3 else lv.reshape(-1, 3)
        m_up = (lv * (dw * cos_up)[:, None]).sum(0)
        m_all = (lv * dw[:, None]).sum(0)
        r_up = float(np.max(np.abs(m_up / e_up - 1))); r_all = float(np.max(np.abs(m_all / e_all - 1)))
        if k == 1:
            print(f"[info] the image given to envmap as is: irradiance off by {r_up:.2%}, "
                  f"integral by {r_all:.2%}")
        else:
            report(f"env_for_mitsuba (k = {k}) keeps the irradiance on an upward plane and the "
                   "integral of L of rfpt's nearest texels", r_up < 2e-4 and r_all < 2e-4,
                   f"relative errors {r_up:.1e}, {r_all:.1e}")
    return all(results)


LLVM19 = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"


def set_variant(name):
    """llvm_ad_rgb needs an LLVM that Dr.Jit accepts: Debian's libllvm19
    (Mesa's LLVM 15 crashes it); DRJIT_LIBLLVM_PATH is set to it when unset.
    Falls back to scalar_rgb (about 8x slower) if the variant cannot start."""
    import mitsuba as mi
    if name.startswith("llvm") and "DRJIT_LIBLLVM_PATH" not in os.environ and os.path.exists(LLVM19):
        os.environ["DRJIT_LIBLLVM_PATH"] = LLVM19
    try:
        mi.set_variant(name)
        if name.startswith("llvm"):
            import drjit as dr
            _ = np.array(dr.arange(mi.Float, 4))      # forces the LLVM backend up
        return name
    except Exception as e:                            # noqa: BLE001
        print(f"warning: variant {name} unavailable ({e}); using scalar_rgb", file=sys.stderr)
        mi.set_variant("scalar_rgb")
        return "scalar_rgb"


def read_env_image(path):
    import mitsuba as mi
    bmp = mi.Bitmap(path)
    bmp = bmp.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, srgb_gamma=False)
    return np.array(bmp, dtype=np.float64)


def relmse(x, y, eps=0.01):
    """rfpt's relMSE (engine/io/metrics.cpp): mean over all values of
    (x - y)^2 / (y^2 + eps), y the reference."""
    return float(np.mean((x - y) ** 2 / (y * y + eps)))


def render_np(mi, scene, spp, seed, h, w):
    img = np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)
    return img.reshape(h, w, -1)[:, :, :3]


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Mitsuba 3 reference renderer for rfpt glTF test scenes")
    ap.add_argument("scene", nargs="?", help="input .gltf")
    ap.add_argument("--size", default="64x64", help="WIDTHxHEIGHT (default 64x64)")
    ap.add_argument("--spp-per-pass", type=int)
    ap.add_argument("--passes", type=int,
                    help="independent passes (seeds 0..K-1); K >= 2 for a variance")
    ap.add_argument("--out", help="output prefix (PREFIX.exr, ...)")
    ap.add_argument("--scale", type=float, default=1.0,
                    help="uniform scale of the whole scene incl. the camera position")
    ap.add_argument("--max-depth", type=int, default=-1,
                    help="integrator max_depth (-1 = unbounded, default; rfpt: 64)")
    ap.add_argument("--rr-depth", type=int, default=5, help="integrator rr_depth (rfpt: 3)")
    ap.add_argument("--seed-offset", type=int, default=0,
                    help="pass i uses seed seed_offset + i")
    ap.add_argument("--variant", default="scalar_rgb",
                    help="Mitsuba variant: scalar_rgb (default) or llvm_ad_rgb (needs libllvm19)")
    ap.add_argument("--env", help="equirect environment (.exr / .hdr), rfpt's --env")
    ap.add_argument("--env-strength", type=float, default=1.0)
    ap.add_argument("--env-rotate", type=float, default=0.0, help="degrees about +Y")
    ap.add_argument("--env-color", help="R,G,B: constant environment (rfpt's --env-color)")
    ap.add_argument("--env-upsample", type=int, default=16,
                    help="k of the nearest-texel emulation (see env_for_mitsuba)")
    ap.add_argument("--relmse-spp", type=int, default=0,
                    help="also render --relmse-seeds images of this many spp and store their "
                         "relMSE against the reference in the json")
    ap.add_argument("--relmse-seeds", type=int, default=8)
    ap.add_argument("--aperture-radius", type=float, default=0.0,
                    help="thin-lens aperture radius (0 = pinhole, default), in the units of "
                         "the rendered scene (after --scale)")
    ap.add_argument("--focus-distance", type=float,
                    help="distance along the view axis to the plane in focus (required with "
                         "--aperture-radius > 0), same units")
    ap.add_argument("--shutter", help="OPEN,CLOSE in animation seconds: a motion-blurred "
                                      "reference, the mean of stills over the shutter")
    ap.add_argument("--shutter-times", type=int, default=16,
                    help="stills per pass at jittered stratified times (default 16)")
    ap.add_argument("--check-conventions", action="store_true",
                    help="verify the envmap and bitmap-uv conventions and exit")
    args = ap.parse_args(argv)

    import mitsuba as mi
    import drjit as dr
    variant = set_variant(args.variant)
    if args.check_conventions:
        ok = check_conventions()
        sys.exit(0 if ok else 1)
    if not args.scene or not args.out or not args.spp_per_pass or not args.passes:
        ap.error("scene, --out, --spp-per-pass and --passes are required")

    w, h = (int(x) for x in args.size.lower().split("x"))
    if args.passes < 2:
        ap.error("--passes must be >= 2 to estimate the variance")
    env = None
    if args.env and args.env_color:
        ap.error("--env and --env-color exclude each other")
    if args.env:
        env = {"image": read_env_image(args.env), "file": os.path.relpath(
            os.path.abspath(args.env), os.getcwd())}
    elif args.env_color:
        env = {"color": [float(x) for x in args.env_color.split(",")]}
    if env is not None:
        env.update({"strength": args.env_strength, "rotate": args.env_rotate,
                    "upsample": args.env_upsample})
    lens = None
    if args.aperture_radius < 0:
        ap.error("--aperture-radius must be >= 0")
    if args.aperture_radius > 0:
        if args.focus_distance is None or args.focus_distance <= 0:
            ap.error("--aperture-radius > 0 needs --focus-distance > 0")
        lens = {"aperture_radius": args.aperture_radius,
                "focus_distance": args.focus_distance}
    shutter = None
    if args.shutter:
        try:
            shutter = [float(x) for x in args.shutter.split(",")]
        except ValueError:
            shutter = []
        if len(shutter) != 2 or not all(map(math.isfinite, shutter)) or shutter[1] < shutter[0]:
            ap.error("--shutter must be OPEN,CLOSE with OPEN <= CLOSE")
        if args.shutter_times < 1:
            ap.error("--shutter-times must be >= 1")
        if args.relmse_spp > 0:
            ap.error("--relmse-spp is for stills only")
    gltf = Gltf(args.scene)

    def load(g):
        with tempfile.TemporaryDirectory(prefix="rfpt_mi_") as tmp:
            sd, info_, warnings_ = build_scene_dict(g, tmp, w, h, args.spp_per_pass,
                                                    args.scale, args.max_depth, args.rr_depth,
                                                    env, lens)
            return mi.load_dict(sd), info_, warnings_

    t0 = time.time()
    scene, info, warnings = load(posed(gltf, 0.5 * (shutter[0] + shutter[1])) if shutter else gltf)
    for wmsg in warnings:
        print("warning:", wmsg, file=sys.stderr)
    t_load = time.time() - t0

    def shutter_pass(i):
        """The mean of --shutter-times stills at jittered stratified times."""
        m = args.shutter_times
        rng = np.random.default_rng(args.seed_offset + i)
        acc = np.zeros((h, w, 3), dtype=np.float64)
        for j in range(m):
            t = shutter[0] + (shutter[1] - shutter[0]) * (j + rng.random()) / m
            sc, _, _ = load(posed(gltf, t))
            acc += render_np(mi, sc, args.spp_per_pass, (args.seed_offset + i) * m + j, h, w)
        return acc / m

    total = np.zeros((h, w, 3), dtype=np.float64)
    total_sq = np.zeros((h, w, 3), dtype=np.float64)
    pass_seconds = []
    t1 = time.time()
    for i in range(args.passes):
        ts = time.time()
        if shutter:
            img = shutter_pass(i)
        else:
            img = render_np(mi, scene, args.spp_per_pass, args.seed_offset + i, h, w)
        total += img
        total_sq += img * img
        pass_seconds.append(time.time() - ts)
        print(f"pass {i + 1}/{args.passes}: {pass_seconds[-1]:.2f} s, "
              f"image mean {img.mean():.5f}", flush=True)
    render_s = time.time() - t1
    k = args.passes
    mean = total / k
    sample_var = np.maximum(total_sq - k * mean * mean, 0.0) / (k - 1)
    var_of_mean = sample_var / k

    relmse_info = None
    if args.relmse_spp > 0:
        # Seeds far from the reference passes' so that no image shares samples with it.
        seeds = [1000000 + args.seed_offset + i for i in range(args.relmse_seeds)]
        vals = []
        for sd_ in seeds:
            x = render_np(mi, scene, args.relmse_spp, sd_, h, w)
            vals.append(relmse(x, mean))
            print(f"relMSE at {args.relmse_spp} spp, seed {sd_}: {vals[-1]:.5f}", flush=True)
        relmse_info = {
            "spp": args.relmse_spp, "seeds": seeds, "values": vals,
            "mean": float(np.mean(vals)), "std": float(np.std(vals, ddof=1)) if len(vals) > 1 else 0.0,
            "eps": 0.01, "against": "this reference's mean (PREFIX.exr)",
            "reference_noise_term": float(np.mean(var_of_mean / (mean * mean + 0.01))),
            "note": "mean over values of (x - ref)^2 / (ref^2 + 0.01), as engine/io/metrics.cpp; "
                    "it includes the reference's own noise term (reference_noise_term)"}

    out_dir = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(out_dir, exist_ok=True)
    write_exr(args.out + ".exr", mean)
    write_exr(args.out + "_var.exr", var_of_mean)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.sqrt(var_of_mean) / mean
    meta = {
        "scene": os.path.relpath(os.path.abspath(args.scene), os.getcwd()),
        "size": [w, h],
        "spp_per_pass": args.spp_per_pass,
        "passes": k,
        "total_spp": args.spp_per_pass * k * (args.shutter_times if shutter else 1),
        "seeds": f"{args.seed_offset}..{args.seed_offset + k - 1}",
        "scale": args.scale,
        "renderer": "mitsuba",
        "mitsuba_version": mi.__version__,
        "drjit_version": dr.__version__,
        "variant": variant,
        "integrator": {"type": info["integrator"], "max_depth": args.max_depth,
                       "rr_depth": args.rr_depth, "hide_emitters": False},
        "environment": info["environment"],
        "sampler": "independent",
        "rfilter": "box",
        "cpu_count": os.cpu_count(),
        "seconds": round(render_s, 3),
        "seconds_load": round(t_load, 3),
        "seconds_per_pass_mean": round(render_s / k, 3),
        "exr_row_order": "top row first",
        "var_exr_meaning": "variance of the per-pixel mean = sample variance across passes (ddof=1) / passes",
        "image_mean_rgb": [float(x) for x in mean.reshape(-1, 3).mean(axis=0)],
        "mean_rel_std_error": float(np.nanmean(rel[np.isfinite(rel)])),
        "camera": info,
        "warnings": warnings,
        "command": "python3 tools/mitsuba_reference.py " + " ".join(
            sys.argv[1:] if argv is None else argv),
    }
    if lens is not None:
        meta["sensor"] = "thinlens"
        meta["aperture_radius"] = lens["aperture_radius"]
        meta["focus_distance"] = lens["focus_distance"]
        meta["lens_units"] = "rendered scene units (after scale), along the view axis"
    if shutter:
        meta["shutter"] = shutter
        meta["shutter_times_per_pass"] = args.shutter_times
        meta["shutter_meaning"] = ("each pass: the mean of stills at jittered stratified times, "
                                   "one per 1/shutter_times of [open, close], spp_per_pass each")
    if relmse_info is not None:
        meta["relmse"] = relmse_info
    with open(args.out + ".json", "w", encoding="utf-8") as f:
        json.dump(meta, f, indent=2)
        f.write("\n")
    print(f"wrote {args.out}.exr, {args.out}_var.exr, {args.out}.json "
          f"({meta['total_spp']} spp, {render_s:.1f} s)")


if __name__ == "__main__":
    assert struct.pack("<I", 1)[0] == 1
    main()
