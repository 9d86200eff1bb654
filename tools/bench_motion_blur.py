#!/usr/bin/env python3
"""What motion blur costs: `rfpt render` of a rigidly animated scene at equal spp, still (posed at
the shutter's middle) against --shutter, interleaved round by round so that a busy machine slows
both alike.

    python3 tools/bench_motion_blur.py [--rounds N] [--size WxH] [--spp N] [--shutter OPEN,CLOSE] [SCENE]

Default scene: assets/motion_blur.gltf (a sliding and a turning box), shutter 0,1. Per round and
for the medians it prints each render's wall seconds (the stats file's wall_seconds: the GpuScene
build, the trace shader's compilation, the frames and the readback) and CPU seconds (user + system
of the whole process, every lavapipe thread included: steadier than wall time on a shared
machine), the same for a 1-spp render of each (the set-up), and the ratios blurred / still of the
totals and of the frame loops (total minus the 1-spp render). Images are not compared (one is
blurred). No thresholds: it prints numbers.
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(binary, scene, out_dir, size, spp, extra):
    stats = os.path.join(out_dir, "s.json")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([binary, "render", scene, "--out", os.path.join(out_dir, "x.exr"), "--size", size,
                    "--spp", str(spp), "--seed", "1", "--quiet", "--stats", stats] + extra, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    with open(stats, encoding="utf-8") as f:
        wall = json.load(f)["wall_seconds"]
    return wall, cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?", default=os.path.join(ROOT, "assets", "motion_blur.gltf"))
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--size", default="128x128")
    ap.add_argument("--spp", type=int, default=128)
    ap.add_argument("--shutter", default="0,1")
    ap.add_argument("--binary", default=os.path.join(ROOT, "build", "rfpt"))
    a = ap.parse_args()
    if not os.access(a.binary, os.X_OK):
        sys.exit(f"bench_motion_blur: {a.binary} not built (cmake --build build)")
    o, c = (float(x) for x in a.shutter.split(","))
    mid = repr(0.5 * (o + c))
    still, blur = ["--time", mid], ["--shutter", a.shutter]
    print(f"scene {os.path.relpath(a.scene, ROOT)}, {a.size}, {a.spp} spp, shutter {a.shutter} "
          f"(still at t={mid}), {a.rounds} rounds, interleaved")
    print("%-7s" % "" + "  ".join("%27s" % h for h in ("wall s: still blur ratio loop_ratio",
                                                         "cpu s: still blur ratio loop_ratio")))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(1, a.rounds + 1):
            s = run(a.binary, a.scene, tmp, a.size, a.spp, still)
            b = run(a.binary, a.scene, tmp, a.size, a.spp, blur)
            s1 = run(a.binary, a.scene, tmp, a.size, 1, still)
            b1 = run(a.binary, a.scene, tmp, a.size, 1, blur)
            rows.append((s, b, s1, b1))
            print(f"{r:<7d}" + line(s, b, s1, b1), flush=True)
    med = [tuple(statistics.median(x[i][k] for x in rows) for k in range(2)) for i in range(4)]
    print(f"{'median':<7s}" + line(*med))
    s, b, s1, b1 = med
    print(f"motion blur / still at equal spp (medians): {b[0] / s[0]:.3f}x wall, {b[1] / s[1]:.3f}x CPU; "
          f"frame loop alone {(b[0] - b1[0]) / (s[0] - s1[0]):.3f}x wall, {(b[1] - b1[1]) / (s[1] - s1[1]):.3f}x CPU")


def line(s, b, s1, b1):
    parts = []
    for k in range(2):
        parts.append("%7.2f %7.2f %6.3f %6.3f" % (s[k], b[k], b[k] / s[k], (b[k] - b1[k]) / (s[k] - s1[k])))
    return "  ".join("%27s" % p for p in parts)


if __name__ == "__main__":
    main()
