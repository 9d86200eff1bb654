#!/usr/bin/env python3
"""Renders real glTF assets with path tracing and radiance filtering at equal wall time and puts
the two PNGs side by side (PT left, RF right) with a caption: the pictures of README.md and docs/lights.md.

    python3 tools/showcase.py --out docs/real --seconds 8 --size 256x256 \\
        NAME=MODEL.gltf[::RENDER OPTIONS] ...

e.g.  WaterBottle_env=/path/WaterBottle.gltf::--env sky.hdr --env-rotate 90
Each entry writes OUT_NAME.png; the renders' stats (spp reached, rays/s) go into OUT_NAME.json.
The assets are not part of this repository: the models are the Khronos glTF sample models
(github.com/KhronosGroup/glTF-Sample-Assets), the environment Poly Haven's venice_sunset_1k.hdr;
any glTF file works."""
import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile

from PIL import Image, ImageDraw

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def render(rfpt, model, extra, method, seconds, size, png, stats):
    cmd = [rfpt, "render", model, "--out", png[:-4] + ".exr", "--png", png, "--size", size, "--method", method,
           "--seconds", str(seconds), "--stats", stats, "--quiet"] + extra
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"showcase: {' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()}")
    with open(stats) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("entries", nargs="+", help="NAME=MODEL[::OPTIONS]")
    ap.add_argument("--out", required=True, help="output prefix, e.g. docs/real")
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--size", default="256x256")
    ap.add_argument("--rfpt", default=os.path.join(REPO, "build", "rfpt"))
    args = ap.parse_args()
    for entry in args.entries:
        name, _, rest = entry.partition("=")
        model, _, opts = rest.partition("::")
        extra = shlex.split(opts)
        with tempfile.TemporaryDirectory() as tmp:
            results, images = {}, []
            # A 1-spp warm-up per method first: lavapipe compiles and caches the pipelines on
            # first use, which would otherwise eat into the first timed budget.
            for method in ("pt", "rf"):
                subprocess.run([args.rfpt, "render", model, "--out", os.path.join(tmp, "warm.exr"), "--size", "16x16", "--spp", "1",
                                "--method", method, "--quiet"] + extra, capture_output=True)
            for method in ("pt", "rf"):
                png = os.path.join(tmp, method + ".png")
                st = render(args.rfpt, model, extra, method, args.seconds, args.size, png, os.path.join(tmp, method + ".json"))
                results[method] = {k: st.get(k) for k in ("spp", "wall_seconds", "rays_per_second", "dropped_samples", "lights", "device")}
                images.append(Image.open(png).convert("RGB"))
            w, h = images[0].size
            bar = 16
            out = Image.new("RGB", (2 * w, h + bar), (0, 0, 0))
            out.paste(images[0], (0, bar))
            out.paste(images[1], (w, bar))
            d = ImageDraw.Draw(out)
            for i, m in enumerate(("pt", "rf")):
                d.text((i * w + 4, 2), f"{m.upper()} {results[m]['spp']} spp, {args.seconds:g} s", fill=(255, 255, 255))
            dst = f"{args.out}_{name}.png"
            os.makedirs(os.path.dirname(os.path.abspath(dst)), exist_ok=True)
            out.save(dst)
            with open(f"{args.out}_{name}.json", "w") as f:
                json.dump({"model": os.path.basename(model), "options": opts, "seconds": args.seconds, "size": args.size,
                           "results": results}, f, indent=1)
            print(f"showcase: {dst}: PT {results['pt']['spp']} spp, RF {results['rf']['spp']} spp ({results['rf']['lights']})")


if __name__ == "__main__":
    main()
