#!/usr/bin/env python3
"""Writes the FLIP validation data of tests/data/flip/: small EXR image pairs and the HDR-FLIP
values NVIDIA's flip-evaluator package computes for them (its Python API with the defaults:
evaluate(reference, test, "HDR")). tests/test_metrics.cpp checks rfpt's C++ port
(engine/io/flip.cpp) against them.

    python3 tools/make_flip_testdata.py [--out-dir tests/data/flip]

Inputs are stored as half floats (small files); FLIP is computed on exactly those half values,
converted to float32. The package's error maps are stored as float32 (channel Y).
Deterministic: a fixed seed, so reruns write the same values (for the same package version).
"""
import argparse
import os
import sys

import numpy as np

try:
    import flip_evaluator
    import OpenEXR
except ImportError as e:  # pragma: no cover
    sys.exit(f"make_flip_testdata: {e.name} missing: python3 -m pip install -r tools/requirements.txt")


def write_exr(path, channels):
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {k: np.ascontiguousarray(v) for k, v in channels.items()}) as f:
        f.write(path)


def write_rgb_half(path, img):
    h = img.astype(np.float16)
    write_exr(path, {"R": h[..., 0], "G": h[..., 1], "B": h[..., 2]})
    return h.astype(np.float32)


def pairs(rng):
    out = []
    # 1. A smooth HDR image with a bright spot; the test has multiplicative Monte Carlo-like noise.
    h, w = 32, 32
    y, x = np.mgrid[0:h, 0:w].astype(np.float32)
    base = np.stack([0.05 + 0.6 * x / w, 0.05 + 0.5 * y / h, 0.2 + 0.1 * np.sin(x / 3.0)], -1)
    spot = 40.0 * np.exp(-((x - 22) ** 2 + (y - 9) ** 2) / 6.0)
    ref = base + spot[..., None] * np.array([1.0, 0.9, 0.7])
    test = ref * rng.lognormal(0.0, 0.5, size=ref.shape)
    out.append(("noise", ref, test))
    # 2. Edges: a checkerboard against a blurred copy of itself (exercises the feature term).
    check = (((x // 4) + (y // 4)) % 2).astype(np.float32)
    ref = np.stack([0.02 + 0.8 * check, 0.02 + 0.7 * check, 0.02 + 0.6 * check], -1)
    k = np.array([1, 4, 6, 4, 1], np.float32) / 16.0
    blur = ref.copy()
    for axis in (0, 1):
        blur = sum(kk * np.roll(blur, s - 2, axis=axis) for s, kk in enumerate(k))
    out.append(("edges", ref, blur))
    # 3. Uniform images: colour term only, checked in closed form by the test too.
    ref = np.full((h, w, 3), 0.18, np.float32)
    test = np.broadcast_to(np.array([0.3, 0.1, 0.05], np.float32), (h, w, 3)).copy()
    out.append(("uniform", ref, test))
    # 4. Not square (40 wide, 24 high), a few black pixels, the test shifted by one pixel.
    h2, w2 = 24, 40
    ref = rng.gamma(2.0, 0.3, size=(h2, w2, 3)).astype(np.float32)
    ref[rng.random((h2, w2)) < 0.1] = 0.0
    test = np.roll(ref, 1, axis=1) * 1.1
    out.append(("rect", ref, test))
    # 5. Dark and high dynamic range: values around 1e-3 with a few pixels near 100.
    ref = (1e-3 * rng.gamma(3.0, 1.0, size=(h, w, 3))).astype(np.float32)
    ref[5, 7] = [100.0, 80.0, 60.0]
    ref[20, 25] = [5.0, 5.0, 5.0]
    test = ref * rng.lognormal(0.0, 0.3, size=ref.shape)
    test[5, 7] = [50.0, 80.0, 60.0]
    out.append(("dark", ref, test))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--out-dir", default=os.path.join(here, "..", "tests", "data", "flip"))
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    rng = np.random.default_rng(20240605)
    lines = ["# name width height mean_flip start_exposure stop_exposure num_exposures",
             f"# flip-evaluator {getattr(flip_evaluator, '__version__', '1.7')}: evaluate(reference, test, 'HDR') defaults"]
    for name, ref, test in pairs(rng):
        ref = write_rgb_half(os.path.join(args.out_dir, f"{name}_ref.exr"), np.asarray(ref, np.float32))
        test = write_rgb_half(os.path.join(args.out_dir, f"{name}_test.exr"), np.asarray(test, np.float32))
        fmap, mean, params = flip_evaluator.evaluate(np.ascontiguousarray(ref), np.ascontiguousarray(test), "HDR",
                                                     applyMagma=False)
        write_exr(os.path.join(args.out_dir, f"{name}_flip.exr"), {"Y": fmap[..., 0].astype(np.float32)})
        h, w = ref.shape[:2]
        lines.append(f"{name} {w} {h} {mean:.9g} {params['startExposure']:.9g} {params['stopExposure']:.9g} "
                     f"{params['numExposures']}")
        print(lines[-1])
    with open(os.path.join(args.out_dir, "expected.txt"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
