#!/usr/bin/env python3
"""Render a Mitsuba 3 (scalar_rgb) reference image of an rfpt glTF test scene.

    python3 tools/mitsuba_reference.py SCENE.gltf --size 64x64 \
        --spp-per-pass N --passes K --out PREFIX [--scale S]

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


def material_params(doc, mi_index):
    """(reflectance rgb, radiance rgb or None, warnings) for a material index."""
    warn = []
    if mi_index is None:
        warn.append("primitive without material: using white Lambertian")
        return [1.0, 1.0, 1.0], None, warn
    m = doc["materials"][mi_index]
    pbr = m.get("pbrMetallicRoughness", {})
    base = pbr.get("baseColorFactor", [1, 1, 1, 1])[:3]
    ext = m.get("extensions", {})
    if pbr.get("metallicFactor", 1.0) != 0.0:
        warn.append(f"material {m.get('name', mi_index)}: metallicFactor != 0 ignored")
    if ext.get("KHR_materials_specular", {}).get("specularFactor", 1.0) != 0.0:
        warn.append(f"material {m.get('name', mi_index)}: specular lobe ignored "
                    "(rendered as pure Lambertian)")
    if "baseColorTexture" in pbr or "emissiveTexture" in m:
        warn.append(f"material {m.get('name', mi_index)}: textures ignored")
    strength = ext.get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
    ef = m.get("emissiveFactor", [0, 0, 0])
    rad = [float(c) * float(strength) for c in ef]
    if max(rad) <= 0.0:
        rad = None
    return [float(c) for c in base], rad, warn


def write_ply(path, pos, nrm, tri):
    with open(path, "wb") as f:
        hdr = ["ply", "format binary_little_endian 1.0",
               f"element vertex {len(pos)}",
               "property float x", "property float y", "property float z"]
        if nrm is not None:
            hdr += ["property float nx", "property float ny", "property float nz"]
        hdr += [f"element face {len(tri)}", "property list uchar int vertex_indices",
                "end_header"]
        f.write(("\n".join(hdr) + "\n").encode("ascii"))
        v = pos if nrm is None else np.concatenate([pos, nrm], axis=1)
        f.write(np.ascontiguousarray(v, dtype="<f4").tobytes())
        rec = np.zeros(len(tri), dtype=[("n", "u1"), ("i", "<i4", (3,))])
        rec["n"] = 3
        rec["i"] = tri
        f.write(rec.tobytes())


def build_scene_dict(gltf, tmpdir, width, height, spp, scale, max_depth, rr_depth):
    import mitsuba as mi
    doc = gltf.doc
    root = np.diag([scale, scale, scale, 1.0])
    scene = {"type": "scene"}
    camera = None
    warnings = []
    nshape = 0
    ntris = 0
    for ni, node, world in gltf.instances(root):
        if "camera" in node and camera is None:
            camera = (ni, node, world)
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
            base, rad, w = material_params(doc, prim.get("material"))
            warnings += w
            fn = os.path.join(tmpdir, f"shape{nshape:04d}.ply")
            write_ply(fn, pos, nrm, tri)
            shape = {"type": "ply", "filename": fn,
                     "face_normals": nrm is None,
                     "bsdf": {"type": "diffuse",
                              "reflectance": {"type": "rgb", "value": base}}}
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
    scene["sensor"] = sensor
    scene["integrator"] = {"type": "path", "max_depth": max_depth,
                           "rr_depth": rr_depth, "hide_emitters": False}
    info = {"camera_node": node.get("name", ni),
            "camera_origin": [float(x) for x in origin],
            "camera_forward": [float(x) for x in fwd],
            "camera_up": [float(x) for x in up],
            "yfov_deg": math.degrees(persp["yfov"]),
            "shapes": nshape, "triangles": ntris}
    return scene, info, warnings


def write_exr(path, img):
    import mitsuba as mi
    bmp = mi.Bitmap(np.ascontiguousarray(img, dtype=np.float32),
                    mi.Bitmap.PixelFormat.RGB)
    bmp.write(path)


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Mitsuba 3 scalar_rgb reference renderer for rfpt glTF test scenes")
    ap.add_argument("scene", help="input .gltf")
    ap.add_argument("--size", default="64x64", help="WIDTHxHEIGHT (default 64x64)")
    ap.add_argument("--spp-per-pass", type=int, required=True)
    ap.add_argument("--passes", type=int, required=True,
                    help="independent passes (seeds 0..K-1); K >= 2 for a variance")
    ap.add_argument("--out", required=True, help="output prefix (PREFIX.exr, ...)")
    ap.add_argument("--scale", type=float, default=1.0,
                    help="uniform scale of the whole scene incl. the camera position")
    ap.add_argument("--max-depth", type=int, default=-1,
                    help="path integrator max_depth (-1 = unbounded, default)")
    ap.add_argument("--rr-depth", type=int, default=5)
    ap.add_argument("--seed-offset", type=int, default=0,
                    help="pass i uses seed seed_offset + i")
    args = ap.parse_args(argv)

    import mitsuba as mi
    import drjit as dr
    mi.set_variant("scalar_rgb")

    w, h = (int(x) for x in args.size.lower().split("x"))
    if args.passes < 2:
        ap.error("--passes must be >= 2 to estimate the variance")
    gltf = Gltf(args.scene)
    t0 = time.time()
    with tempfile.TemporaryDirectory(prefix="rfpt_mi_") as tmp:
        sd, info, warnings = build_scene_dict(gltf, tmp, w, h, args.spp_per_pass,
                                              args.scale, args.max_depth, args.rr_depth)
        for wmsg in warnings:
            print("warning:", wmsg, file=sys.stderr)
        scene = mi.load_dict(sd)
    t_load = time.time() - t0

    total = np.zeros((h, w, 3), dtype=np.float64)
    total_sq = np.zeros((h, w, 3), dtype=np.float64)
    pass_seconds = []
    t1 = time.time()
    for i in range(args.passes):
        ts = time.time()
        img = np.array(mi.render(scene, spp=args.spp_per_pass,
                                 seed=args.seed_offset + i), dtype=np.float64)
        img = img.reshape(h, w, -1)[:, :, :3]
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
        "total_spp": args.spp_per_pass * k,
        "seeds": [args.seed_offset + i for i in range(k)],
        "scale": args.scale,
        "renderer": "mitsuba",
        "mitsuba_version": mi.__version__,
        "drjit_version": dr.__version__,
        "variant": "scalar_rgb",
        "integrator": {"type": "path", "max_depth": args.max_depth,
                       "rr_depth": args.rr_depth, "hide_emitters": False},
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
    with open(args.out + ".json", "w", encoding="utf-8") as f:
        json.dump(meta, f, indent=2)
        f.write("\n")
    print(f"wrote {args.out}.exr, {args.out}_var.exr, {args.out}.json "
          f"({meta['total_spp']} spp, {render_s:.1f} s)")


if __name__ == "__main__":
    assert struct.pack("<I", 1)[0] == 1
    main()
