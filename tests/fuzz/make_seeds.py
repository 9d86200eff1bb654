#!/usr/bin/env python3
"""Writes the fuzzer's seed inputs to OUTDIR: the repository's assets/*.gltf, their .glb
conversions (the data-URI buffer and images moved into the BIN chunk), small hand-made scenes
(indexed/strip/fan, normalized texcoords, tangents, cameras, matrices, an embedded PNG) and
malformed variants (truncated GLB, bad chunk lengths, out-of-range accessors and views, a node
cycle, sparse accessors, unimplemented required extensions). build_and_run.sh merges them into
tests/fuzz/corpus/ with -merge=1, which keeps only inputs that add coverage."""
import base64, json, os, struct, sys, zlib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
out = sys.argv[1]
os.makedirs(out, exist_ok=True)
n = 0


def put(name, data):
    global n
    n += 1
    with open(os.path.join(out, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def glb(doc, binary):
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    binary += b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<I4s", len(js), b"JSON") + js
    if binary:
        chunks += struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def data_uri(b, mime="application/octet-stream"):
    return "data:%s;base64,%s" % (mime, base64.b64encode(b).decode())


def to_glb(doc):
    """Moves every data-URI buffer and image into one BIN chunk."""
    doc = json.loads(json.dumps(doc))
    binary = b""
    offsets = []
    for b in doc.get("buffers", []):
        raw = base64.b64decode(b["uri"].split(",", 1)[1])
        offsets.append(len(binary))
        binary += raw + b"\0" * (-len(raw) % 4)
    for bv in doc.get("bufferViews", []):
        bv["byteOffset"] = bv.get("byteOffset", 0) + offsets[bv["buffer"]]
        bv["buffer"] = 0
    for img in doc.get("images", []):
        if img.get("uri", "").startswith("data:"):
            raw = base64.b64decode(img.pop("uri").split(",", 1)[1])
            doc.setdefault("bufferViews", []).append({"buffer": 0, "byteOffset": len(binary), "byteLength": len(raw)})
            img["bufferView"] = len(doc["bufferViews"]) - 1
            img.setdefault("mimeType", "image/png")
            binary += raw + b"\0" * (-len(raw) % 4)
    doc["buffers"] = [{"byteLength": len(binary)}]
    return glb(doc, binary)


def png(w, h, rgb):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    rows = b"".join(b"\0" + bytes(rgb) * w for _ in range(h))
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) + \
        chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


for f in sorted(os.listdir(os.path.join(ROOT, "assets"))):
    if f.endswith(".gltf"):
        text = open(os.path.join(ROOT, "assets", f), "rb").read()
        put("asset_" + f, text)
        put("asset_" + f[:-5] + ".glb", to_glb(json.loads(text)))

# A small triangle scene: positions, normals, uint8-normalized texcoords, tangents, ushort indices.
pos = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
nrm = struct.pack("<9f", 0, 0, 1, 0, 0, 1, 0, 0, 1)
uv = bytes([0, 0, 255, 0, 0, 255, 0, 0])  # 3 x vec2 ubyte, padded to 8
tan = struct.pack("<12f", 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1)
idx = struct.pack("<3H", 0, 1, 2) + b"\0\0"
binary = pos + nrm + uv + tan + idx
o = [0, 36, 72, 80, 128]


def tri_doc(**extra):
    d = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0, "rotation": [0, 0, 0.3826834, 0.9238795], "scale": [2, 2, 2], "translation": [0, 0, -3], "children": [2]},
                  {"camera": 0, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1]}, {"mesh": 0}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2, "TANGENT": 3}, "indices": 4, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.5, 0.2, 1], "metallicFactor": 0.1, "roughnessFactor": 0.4,
                                                "baseColorTexture": {"index": 0}},
                       "normalTexture": {"index": 0, "scale": 0.5}, "emissiveFactor": [1, 1, 1],
                       "alphaMode": "MASK", "alphaCutoff": 0.3, "doubleSided": True,
                       "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 3},
                                      "KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1, 0.9, 0.8]}}}],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"wrapS": 33071, "wrapT": 10497, "magFilter": 9728}],
        "images": [{"uri": data_uri(png(2, 2, [200, 100, 50]), "image/png")}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5121, "normalized": True, "count": 3, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC4"},
            {"bufferView": 4, "componentType": 5123, "count": 3, "type": "SCALAR"}],
        "bufferViews": [{"buffer": 0, "byteOffset": o[0], "byteLength": 36}, {"buffer": 0, "byteOffset": o[1], "byteLength": 36},
                        {"buffer": 0, "byteOffset": o[2], "byteLength": 6}, {"buffer": 0, "byteOffset": o[3], "byteLength": 48},
                        {"buffer": 0, "byteOffset": o[4], "byteLength": 6}],
        "buffers": [{"byteLength": len(binary), "uri": data_uri(binary)}],
    }
    d.update(extra)
    return d


base = tri_doc()
put("tri.gltf", json.dumps(base))
put("tri.glb", to_glb(base))

variants = {}
d = tri_doc(); d["meshes"][0]["primitives"][0]["mode"] = 5; variants["strip"] = d
d = tri_doc(); d["meshes"][0]["primitives"][0]["mode"] = 6; del d["meshes"][0]["primitives"][0]["indices"]; variants["fan_noindex"] = d
d = tri_doc(); del d["meshes"][0]["primitives"][0]["attributes"]["NORMAL"]; del d["meshes"][0]["primitives"][0]["attributes"]["TANGENT"]; variants["flat_derived_tangents"] = d
d = tri_doc(); d["meshes"][0]["primitives"][0]["mode"] = 1; variants["lines"] = d
d = tri_doc(); d["accessors"][4]["byteOffset"] = 4; variants["index_past_view"] = d
d = tri_doc(); d["bufferViews"][0]["byteLength"] = 4000; variants["view_past_buffer"] = d
d = tri_doc(); d["bufferViews"][0]["byteStride"] = 4; variants["stride_small"] = d
d = tri_doc(); d["accessors"][0]["sparse"] = {"count": 1, "indices": {"bufferView": 4, "componentType": 5123}, "values": {"bufferView": 0}}; variants["sparse"] = d
d = tri_doc(); d["nodes"][2]["children"] = [0]; variants["cycle"] = d
d = tri_doc(); d["extensionsRequired"] = ["KHR_draco_mesh_compression"]; d["extensionsUsed"] = ["KHR_draco_mesh_compression"]
d["meshes"][0]["primitives"][0]["extensions"] = {"KHR_draco_mesh_compression": {"bufferView": 9, "attributes": {"POSITION": 0}}}; variants["draco"] = d
d = tri_doc(); d["extensionsRequired"] = ["EXT_meshopt_compression", "KHR_texture_transform"]; variants["meshopt"] = d
d = tri_doc(); d["images"][0] = {"uri": data_uri(b"\x89PNG\r\n\x1a\n garbage", "image/png")}; variants["bad_png"] = d
d = tri_doc(); d["accessors"][0]["componentType"] = 5121; d["accessors"][0]["normalized"] = True; variants["quantized_pos"] = d
d = tri_doc(); d["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = [-1, 0, 0, 1]; variants["neg_factor"] = d
# Regression inputs of what the loader now refuses (notes/fuzzing.md): shared children 24 deep
# (2^24 instances before), a PNM header declaring 9000x9000 as a texture (243 MB decoded before),
# a PNG header of 10000x10000 (beyond the size limit), a camera with zero scale, 20000 nested
# arrays in "extras" (a stack overflow in tinygltf's recursive ParseJsonAsValue before).
d = tri_doc(); d["nodes"] = [{"children": [i + 1, i + 1]} for i in range(24)] + [{"mesh": 0}]; d["scenes"] = [{"nodes": [0]}]
variants["regress_shared_children"] = d
d = tri_doc(); d["images"][0] = {"uri": data_uri(b"P6 9000 9000 255\n", "image/png")}; variants["regress_pnm_header"] = d
big = bytearray(png(2, 2, [1, 2, 3])); big[16:24] = struct.pack(">II", 10000, 10000)
d = tri_doc(); d["images"][0] = {"uri": data_uri(bytes(big), "image/png")}; variants["regress_png_huge_header"] = d
d = tri_doc(); d["nodes"][1] = {"camera": 0, "scale": [0, 0, 0]}; variants["regress_camera_zero_scale"] = d
# Animations on the nodes: LINEAR translation, float and normalised-short rotations, CUBICSPLINE
# scale, over their own buffer; then the sampler and channel faults the loader refuses.
anim_bin = (struct.pack("<2f", 0, 1) + struct.pack("<6f", 0, 0, -3, 1, 0, -3) + struct.pack("<8f", 0, 0, 0, 1, 0, 0.7071068, 0, 0.7071068) +
            struct.pack("<8h", 0, 0, 0, 32767, 0, -23170, 0, -23170) + struct.pack("<18f", *[0.1 * i for i in range(18)]))


def anim_doc():
    d = tri_doc()
    d["buffers"].append({"byteLength": len(anim_bin), "uri": data_uri(anim_bin)})
    for offset, length in [(0, 8), (8, 24), (32, 32), (64, 16), (80, 72)]:
        d["bufferViews"].append({"buffer": 1, "byteOffset": offset, "byteLength": length})
    d["accessors"] += [{"bufferView": 5, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1]},
                       {"bufferView": 6, "componentType": 5126, "count": 2, "type": "VEC3"},
                       {"bufferView": 7, "componentType": 5126, "count": 2, "type": "VEC4"},
                       {"bufferView": 8, "componentType": 5122, "normalized": True, "count": 2, "type": "VEC4"},
                       {"bufferView": 9, "componentType": 5126, "count": 6, "type": "VEC3"}]
    d["animations"] = [{"name": "move", "samplers": [{"input": 5, "output": 6}, {"input": 5, "output": 7, "interpolation": "STEP"},
                                                     {"input": 5, "output": 8}, {"input": 5, "output": 9, "interpolation": "CUBICSPLINE"}],
                        "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}},
                                     {"sampler": 1, "target": {"node": 0, "path": "rotation"}},
                                     {"sampler": 2, "target": {"node": 2, "path": "rotation"}},
                                     {"sampler": 3, "target": {"node": 2, "path": "scale"}}]}]
    return d


variants["anim"] = anim_doc()
d = anim_doc(); d["animations"][0]["samplers"][3]["output"] = 6; variants["anim_cubic_count"] = d
d = anim_doc(); d["animations"][0]["channels"][0]["target"]["node"] = 9; variants["anim_missing_node"] = d
d = anim_doc(); d["animations"][0]["channels"][1]["target"]["path"] = "weights"; variants["anim_weights_not_scalar"] = d
d = anim_doc(); d["animations"][0]["channels"][0]["target"]["node"] = 1; variants["anim_matrix_node"] = d
regress_deep = json.dumps(tri_doc())[:-1] + ', "extras": ' + "[" * 20000 + "]" * 20000 + "}"  # stack overflow in tinygltf before
put("regress_deep_extras.gltf", regress_deep)
for k, v in variants.items():
    put(k + ".gltf", json.dumps(v))
put("strip.glb", to_glb(variants["strip"]))
put("draco.glb", to_glb(variants["draco"]))

g = to_glb(base)
put("glb_truncated.glb", g[:len(g) // 2])
put("glb_bad_total_len.glb", g[:8] + struct.pack("<I", len(g) * 4) + g[12:])
jlen = struct.unpack("<I", g[12:16])[0]
put("glb_bad_json_len.glb", g[:12] + struct.pack("<I", jlen + 1000) + g[16:])
put("glb_bad_bin_len.glb", g[:20 + jlen] + struct.pack("<I", 0xFFFFFF00) + g[24 + jlen:])
put("glb_no_bin.glb", glb(json.loads(json.dumps(base).replace('"uri": "data:application', '"x": "data:application')), b""))
put("json_truncated.gltf", json.dumps(base)[:700])
put("json_empty_obj.gltf", "{}")
put("json_bad_base64.gltf", json.dumps(base).replace(";base64,AAAA", ";base64,!!!!", 1))
print("make_seeds: %d inputs in %s" % (n, out))
