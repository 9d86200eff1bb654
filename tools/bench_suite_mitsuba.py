#!/usr/bin/env python3
"""rfpt vs Mitsuba 3 on the scene-complexity suite, same scenes, camera, size and spp,
on the same CPU, side by side.

    python3 tools/make_bench_scenes.py --out build/bench_scenes --assets DIR
    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 \\
        python3 tools/bench_suite_mitsuba.py --suite build/bench_scenes [--size 256x256 --spp 16]

Per scene: rfpt (`build/rfpt render SCENE --spp N --stats`, path tracing, its defaults; the
"render" time is the GPU time of the passes, i.e. lavapipe's work without loading and pipeline
compilation; RFPT_BVH_PREP is passed through, e.g. RFPT_BVH_PREP=off for the levers off) and
Mitsuba 3 `llvm_ad_rgb` (`path` integrator, max_depth unbounded, rr_depth 3 like rfpt's Russian
roulette from bounce 3; the scene converted by tools/mitsuba_reference.py's build_scene_dict, all
materials Lambertian there; alpha-MASK materials wrapped in Mitsuba's `mask` BSDF with the base
colour texture's alpha, exact for the suite's binary masks); Mitsuba's render time is that of
mi.render after a 1-spp warm-up render (JIT compilation and kernel caching stay out), its load time
is reported apart.  Prints a table with both times and rfpt / Mitsuba, and the image-mean ratio as
a sanity check that the two rendered the same thing (noise, and rfpt's GGX-free Lambertian
materials, keep it near but not at 1).  A scene absent from the suite directory is reported and
skipped.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mitsuba_reference as mr  # noqa: E402

SCENES = ["cornell", "cad", "instances", "interior", "engine", "sponza"]
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scene_file(suite, name):
    if name == "cornell":
        return os.path.join(REPO, "assets", "cornell.gltf")
    return os.path.join(suite, name + ".gltf")


def patch_alpha_mask():
    """build_scene_dict treats every material as opaque and one-sided; make diffuse materials
    two-sided as rfpt shades them, and wrap MASK ones in `mask`."""
    orig = mr.material_params

    def material_params(gltf, mi_index, tmpdir):
        bsdf, rad, medium, needs_uv, warn = orig(gltf, mi_index, tmpdir)
        # rfpt shades a surface on the side the ray arrives from; Mitsuba's diffuse is one-sided
        # (black from behind). The suite's zero-thickness plates (cad) show both sides: without
        # `twosided` Mitsuba's image mean was 4.6 % lower there (0.0589 against rfpt's 0.0616;
        # two-sided 0.0615, 128², 64 spp).
        if rad is None and medium is None and bsdf.get("type") == "diffuse":
            bsdf = {"type": "twosided", "bsdf": bsdf}
        if mi_index is None:
            return bsdf, rad, medium, needs_uv, warn
        m = gltf.doc["materials"][mi_index]
        if m.get("alphaMode") == "MASK":
            pbr = m.get("pbrMetallicRoughness", {})
            info = pbr.get("baseColorTexture")
            cutoff = float(m.get("alphaCutoff", 0.5))
            if info is not None:
                import mitsuba as mi
                tex = gltf.doc["textures"][info["index"]]
                img = mr.decode_image(gltf, tex["source"], tmpdir)
                if img.shape[2] == 4:
                    alpha = img[:, :, 3:4].astype(np.float64) / 255.0 * pbr.get("baseColorFactor", [1, 1, 1, 1])[3]
                    opacity = (alpha >= cutoff).astype(np.float32)  # rfpt's alpha test, as a binary mask
                    samp = gltf.doc["samplers"][tex["sampler"]] if "sampler" in tex else {}
                    nearest = samp.get("magFilter") == mr.GL_NEAREST
                    if not nearest:
                        warn.append(f"material {m.get('name')}: MASK with a bilinear texture: cut-out binarised per texel")
                    bsdf = {"type": "mask", "opacity": {"type": "bitmap", "bitmap": mi.Bitmap(np.ascontiguousarray(opacity)),
                                                        "raw": True, "filter_type": "nearest"}, "nested": bsdf}
                    needs_uv = True
                    if not m.get("doubleSided", False):
                        warn.append(f"material {m.get('name')}: single-sided MASK material")
        return bsdf, rad, medium, needs_uv, warn
    mr.material_params = material_params


def run_rfpt(rfpt, scene, w, h, spp, tmp):
    stats = os.path.join(tmp, "rfpt_stats.json")
    out = os.path.join(tmp, "rfpt.exr")
    t0 = time.time()
    subprocess.run([rfpt, "render", scene, "--size", f"{w}x{h}", "--spp", str(spp), "--out", out, "--stats", stats, "--quiet"],
                   check=True)
    total = time.time() - t0
    with open(stats) as f:
        st = json.load(f)
    import mitsuba as mi
    img = np.array(mi.Bitmap(out), dtype=np.float64)[:, :, :3]
    return {"gpu_s": st["gpu_ms_total"] / 1000.0, "wall_s": st["wall_seconds"], "process_s": total,
            "rays_per_s": st["rays"] / (st["gpu_ms_total"] / 1000.0), "mean": float(img.mean())}


def run_mitsuba(scene_path, w, h, spp, rr_depth, max_depth, tmp):
    import mitsuba as mi
    gltf = mr.Gltf(scene_path)
    t0 = time.time()
    sd, info, warnings = mr.build_scene_dict(gltf, tmp, w, h, spp, 1.0, max_depth, rr_depth, None)
    scene = mi.load_dict(sd)
    t_load = time.time() - t0
    t1 = time.time()
    mr.render_np(mi, scene, 1, 1000, h, w)  # warm-up: JIT compilation
    t_warm = time.time() - t1
    t2 = time.time()
    img = mr.render_np(mi, scene, spp, 0, h, w)
    t_render = time.time() - t2
    return {"load_s": t_load, "warmup_s": t_warm, "render_s": t_render, "mean": float(img.mean()), "triangles": info["triangles"],
            "shapes": info["shapes"], "warnings": sorted(set(warnings))}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--suite", default=os.environ.get("RFPT_BENCH_SCENES", "build/bench_scenes"))
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--size", default="256x256")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--rr-depth", type=int, default=3)
    ap.add_argument("--max-depth", type=int, default=-1)
    ap.add_argument("--rfpt", default=os.path.join(REPO, "build", "rfpt"))
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--json", help="write the results here too")
    a = ap.parse_args()
    w, h = (int(x) for x in a.size.lower().split("x"))
    variant = mr.set_variant(a.variant)
    patch_alpha_mask()
    rows = []
    print(f"rfpt {a.rfpt} (RFPT_BVH_PREP={os.environ.get('RFPT_BVH_PREP', 'default')}) vs Mitsuba {variant}; {w}x{h}, {a.spp} spp, "
          f"rr_depth {a.rr_depth}, max_depth {a.max_depth}", flush=True)
    for name in a.scenes.split(","):
        path = scene_file(a.suite, name)
        if not os.path.isfile(path):
            print(f"{name}: ABSENT ({path}; tools/make_bench_scenes.py writes it, engine/sponza need --assets)", flush=True)
            continue
        with tempfile.TemporaryDirectory(prefix="rfpt_suite_") as tmp:
            r = run_rfpt(a.rfpt, path, w, h, a.spp, tmp)
            m = run_mitsuba(path, w, h, a.spp, a.rr_depth, a.max_depth, tmp)
        row = {"scene": name, "rfpt": r, "mitsuba": m, "ratio": r["gpu_s"] / m["render_s"]}
        rows.append(row)
        print(f"{name}: rfpt {r['gpu_s']:.2f} s ({r['rays_per_s'] / 1e6:.3f} Mrays/s), Mitsuba {m['render_s']:.2f} s "
              f"(load {m['load_s']:.1f} s, warm-up {m['warmup_s']:.1f} s): rfpt/Mitsuba {row['ratio']:.1f}x; "
              f"image means {r['mean']:.4f} / {m['mean']:.4f}", flush=True)
        for wmsg in m["warnings"][:4]:
            print(f"    mitsuba warning: {wmsg}")
    print("\n| scene | triangles | rfpt PT s (GPU) | Mitsuba llvm_ad_rgb s | rfpt / Mitsuba | image means rfpt / Mitsuba |")
    print("|---|---:|---:|---:|---:|---:|")
    for row in rows:
        r, m = row["rfpt"], row["mitsuba"]
        print(f"| {row['scene']} | {m['triangles']} | {r['gpu_s']:.2f} | {m['render_s']:.2f} | {row['ratio']:.1f}x | "
              f"{r['mean']:.4f} / {m['mean']:.4f} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
