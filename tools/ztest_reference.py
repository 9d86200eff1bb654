#!/usr/bin/env python3
"""Per-pixel agreement of an image with a Mitsuba reference, by the statistics
of the C++ agreement tests (tests/test_reference.cpp, test_reference_lights.cpp).

    python3 tools/ztest_reference.py IMAGE.exr tests/reference/point_light_64
    python3 tools/ztest_reference.py --mitsuba PREFIX tests/reference/point_light_64

IMAGE.exr is what `rfpt render ... --sampler independent --aov variance`
writes (main R,G,B layer + variance.R/G/B).  With --mitsuba, PREFIX.exr and
PREFIX_var.exr (another mitsuba_reference.py output, other seeds) are the
candidate: a check that the reference and the thresholds are consistent (an
agreeing renderer passes).  Prints mean z^2, the image means in standard
errors, the values beyond 5 sigma, and the worst pixels; exit 1 if a test
threshold fails.  Needs numpy and either OpenEXR (tools/requirements.txt) or
mitsuba to read EXR files.
"""

import argparse
import sys

import numpy as np


def read_exr(path, channels):
    try:
        import OpenEXR
        with OpenEXR.File(path, separate_channels=True) as f:
            ch = f.channels()
            return np.stack([np.asarray(ch[c].pixels, dtype=np.float64) for c in channels], axis=-1)
    except ImportError:
        import mitsuba as mi
        mi.set_variant("scalar_rgb")
        bmp = mi.Bitmap(path)
        if channels == ["R", "G", "B"]:
            return np.array(bmp, dtype=np.float64)[:, :, :3]
        layers = dict(bmp.split())
        name = channels[0].split(".")[0]
        return np.array(layers[name], dtype=np.float64)[:, :, :3]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("image")
    ap.add_argument("reference", help="reference prefix (PREFIX.exr, PREFIX_var.exr)")
    ap.add_argument("--mitsuba", action="store_true",
                    help="IMAGE is a mitsuba_reference.py prefix, not an rfpt EXR")
    args = ap.parse_args()
    rgb = ["R", "G", "B"]
    if args.mitsuba:
        a = read_exr(args.image + ".exr", rgb)
        va = read_exr(args.image + "_var.exr", rgb)
    else:
        a = read_exr(args.image, rgb)
        va = read_exr(args.image, ["variance.R", "variance.G", "variance.B"])
    b = read_exr(args.reference + ".exr", rgb)
    vb = read_exr(args.reference + "_var.exr", rgb)
    assert a.shape == b.shape, (a.shape, b.shape)
    v = va + vb
    quiet = v <= 1e-12 * np.maximum(1.0, b * b)
    bad_quiet = quiet & (np.abs(a - b) > 1e-4 * np.maximum(1.0, b))
    noisy = ~quiet
    z = np.zeros_like(a)
    z[noisy] = (a[noisy] - b[noisy]) / np.sqrt(v[noisy])
    n = int(noisy.sum())
    mean_z2 = float(np.mean(z[noisy] ** 2))
    outliers = int(np.sum(np.abs(z) > 5.0))
    se = np.sqrt(v.sum()) / a.size
    dm = (a.mean() - b.mean()) / se
    print(f"mean z^2 {mean_z2:.3f} over {n} values (test: 1 +- 0.15); image means {a.mean():.6f} vs "
          f"{b.mean():.6f}: {dm:+.2f} sigma (test: within 4); {outliers} beyond 5 sigma "
          f"(test: < {1e-3 * n + 2:.1f}); {int(bad_quiet.sum())} noise-free values disagree")
    zpix = np.sqrt(np.sum(z * z, axis=2))
    worst = np.argsort(zpix.reshape(-1))[::-1][:5]
    for k in worst:
        y, x = divmod(int(k), a.shape[1])
        print(f"  pixel (x {x}, y {y}): image {np.round(a[y, x], 5).tolist()} reference "
              f"{np.round(b[y, x], 5).tolist()} z {np.round(z[y, x], 2).tolist()}")
    ok = (abs(mean_z2 - 1.0) < 0.15 and abs(dm) < 4.0 and outliers < 1e-3 * n + 2.0
          and not bad_quiet.any())
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
