#!/usr/bin/env python3
"""rfpt compare: error against wall time of several rendering methods on one scene.

    rfpt compare SCENE --out DIR (--seconds 0.5,1,2,4,8 | --spp 1,2,4,...) [options]
    python3 tools/rfpt_compare.py SCENE --out DIR ...        (the same; rfpt compare execs this)

Every method runs at every budget as its own `rfpt render` process (a cold start: Vulkan set-up,
scene load and acceleration structures included), and the wall time of the whole run is measured,
so that filtering and denoising costs count. Methods:

  pt, rf, atrous, ...  passed to `rfpt render --method NAME`; a method the renderer rejects
                       (exit 2 naming --method) is reported as unavailable and skipped
  LABEL=METHOD ARGS    a variant: METHOD with extra `rfpt render` arguments, reported as LABEL,
                       e.g. 'rf_direct=rf --rf-direct' (quote the whole --methods value)
  pt+oidn, rf+oidn     `rfpt render --method pt|rf --denoise oidn`: the renderer's own denoiser stage
                       (docs/denoising.md), its time inside the render's wall time
  rf+oidn-clean        the same for rf with --denoise-aux clean (OIDN's cleanAux)
  oidn                 Intel Open Image Denoise (pyoidn, RT filter, hdr, quality high) on a path-
                       traced image with its albedo and normal AOVs; its time is the render's wall
                       time plus the denoiser's (device creation, filter commit and execution, EXR
                       read and write)

Metrics (relMSE with eps = 0.01, MSE, SMAPE, FLIP) come from `rfpt diff`, the same code as the CI
image diffs (engine/io/metrics.cpp). Without --reference, a path-traced reference is rendered at
--reference-spp with --reference-seed (not the methods' seed, so that its noise is independent of
theirs) and cached, keyed by the SHA-256 of the scene (file and external buffers/images; for
builtin:NAME, assets/NAME.gltf) and the settings.

Writes into DIR: metrics.csv, error_vs_time.png, images/ (EXR and tone-mapped PNG of every run, FLIP
maps at the largest budget), crops/ (the regions of most error, magnified, side by side),
reference.exr/.png and index.html; with --region NAME=X,Y,W,H (repeatable) every metric on that crop
as well (columns NAME_relmse, ... in metrics.csv, a table on stdout, the cropped EXRs in regions/).
Exit codes: 0 success, 2 bad input or usage (one line), 3 a render failed on the device.
"""
import argparse
import csv
import hashlib
import shlex
import html
import io
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

EXR_MAGIC = b"\x76\x2f\x31\x01"
REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
METRICS = ("relmse", "mse", "smape", "flip")
METRIC_LABELS = {"relmse": "relMSE (eps 0.01)", "mse": "MSE", "smape": "SMAPE", "flip": "FLIP (HDR)"}
CACHE_VERSION = "rfpt-compare-reference-v2"  # v2: with the variance AOV


class UsageError(Exception):
    """Bad input or usage: exit 2 with one line."""


class DeviceFailure(Exception):
    """A render failed for another reason than bad input: exit 3."""


def log(args, msg):
    if not args.quiet:
        print(f"rfpt compare: {msg}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------
# Modules

def import_modules(need_oidn):
    """Imports the third-party modules, or raises UsageError naming the missing one."""
    mods = {}
    names = [("numpy", "numpy"), ("OpenEXR", "OpenEXR"), ("matplotlib", "matplotlib")]
    if need_oidn:
        names.append(("pyoidn", "pyoidn"))
    for mod, pip in names:
        try:
            mods[mod] = __import__(mod)
        except ImportError as e:
            raise UsageError(f"Python module '{mod}' is missing ({e}); install the requirements with "
                             f"'python3 -m pip install -r {os.path.join(REPO, 'tools', 'requirements.txt')}' "
                             f"or 'bash scripts/install-deps.sh' (pip package {pip})")
    mods["matplotlib"].use("Agg")
    return mods


# ---------------------------------------------------------------------------------------------
# Arguments

def parse_list(text, what, conv):
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise UsageError(f"{what} needs a comma-separated list, got '{text}'")
    out = []
    for t in items:
        try:
            v = conv(t)
        except ValueError:
            raise UsageError(f"{what}: '{t}' is not a valid value")
        if not (v > 0) or (isinstance(v, float) and not math.isfinite(v)):
            raise UsageError(f"{what}: '{t}' must be positive")
        out.append(v)
    if len(set(out)) != len(out):
        raise UsageError(f"{what}: values repeat in '{text}'")
    return sorted(out)


def parse_size(text):
    m = re.fullmatch(r"(\d{1,5})x(\d{1,5})", text or "")
    if not m or not (1 <= int(m.group(1)) <= 16384 and 1 <= int(m.group(2)) <= 16384):
        raise UsageError(f"--size must be WxH with 1 <= W, H <= 16384, got '{text}'")
    return int(m.group(1)), int(m.group(2))


def parse_regions(texts, size):
    """[(name, x, y, w, h)] from --region values, each inside the image."""
    out = []
    for t in texts:
        m = re.fullmatch(r"([a-z0-9_]+)=(\d{1,5}),(\d{1,5}),(\d{1,5}),(\d{1,5})", t)
        if not m:
            raise UsageError(f"--region must be NAME=X,Y,W,H (NAME of a-z, 0-9, _), got '{t}'")
        name, (x, y, w, h) = m.group(1), (int(v) for v in m.groups()[1:])
        if w < 1 or h < 1 or x + w > size[0] or y + h > size[1]:
            raise UsageError(f"--region {name}: {w}x{h} at ({x}, {y}) is not inside the {size[0]}x{size[1]} image")
        if name in [r[0] for r in out]:
            raise UsageError(f"--region: the name '{name}' repeats")
        out.append((name, x, y, w, h))
    return out


class Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(message)


def make_parser():
    p = Parser(prog="rfpt compare", formatter_class=argparse.RawDescriptionHelpFormatter,
               description="Error against wall time of rendering methods on one scene (see tools/README.md).",
               epilog="exit codes: 0 success, 2 bad input or usage, 3 a render failed on the device")
    p.add_argument("scene", help=".gltf/.glb file or builtin:NAME")
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument("--methods", default="pt,rf,atrous,oidn", help="comma-separated (default pt,rf,atrous,oidn)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--seconds", help="wall-time budgets, e.g. 0.5,1,2,4,8,16")
    g.add_argument("--spp", help="sample budgets, e.g. 1,2,4,8")
    p.add_argument("--size", help="WxH (default: the reference's size, else 256x256)")
    p.add_argument("--reference", help="reference EXR (linear RGB, the same size); default: render and cache one")
    p.add_argument("--reference-spp", type=int, default=4096, help="spp of a rendered reference (default 4096)")
    p.add_argument("--reference-seed", type=int, default=1000003, help="seed of a rendered reference (default 1000003)")
    p.add_argument("--seed", type=int, default=0, help="seed of every method's render (default 0)")
    p.add_argument("--cache-dir", help="reference cache (default $XDG_CACHE_HOME/rfpt or ~/.cache/rfpt, "
                                       "else DIR/../.rfpt-cache)")
    p.add_argument("--crops", type=int, default=3, help="number of most-error regions (default 3)")
    p.add_argument("--crop-size", type=int, default=32, help="region size in pixels (default 32, at most a quarter of the image)")
    p.add_argument("--region", action="append", default=[], metavar="NAME=X,Y,W,H",
                   help="also measure every metric on this crop (pixels, top-left origin; repeatable), "
                        "e.g. --region near_blur=0,40,24,24: columns NAME_relmse, NAME_flip, ... in metrics.csv")
    p.add_argument("--magnify", type=int, default=4, help="crop magnification, nearest neighbour (default 4)")
    p.add_argument("--exposure", type=float, default=1.0, help="PNG exposure (default 1)")
    p.add_argument("--rfpt", help="the rfpt binary (default $RFPT_BINARY, else build/rfpt)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument("--render-args", default="",
                   help="extra `rfpt render` options for every render, the reference's included, written with '=', "
                        "e.g. --render-args='--env sky.hdr --env-strength 2' (part of the reference's cache key)")
    return p


# ---------------------------------------------------------------------------------------------
# Files

def replace_atomically(path, write_tmp, suffix=""):
    """Calls write_tmp(tmp_path) on a temporary file beside path, then renames it over path: a
    failed or interrupted write never leaves a half-written output."""
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".tmp.", suffix=suffix, dir=d)
    os.close(fd)
    try:
        write_tmp(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_atomically(path, data, mode="wb"):
    def write(tmp):
        with open(tmp, mode) as f:
            f.write(data)
    replace_atomically(path, write)


def png_bytes(rgb8):
    """8-bit RGB (H, W, 3) uint8 to PNG bytes (filter 0, zlib)."""
    h, w, _ = rgb8.shape
    raw = b"".join(b"\x00" + rgb8[y].tobytes() for y in range(h))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def tonemap(np, rgb, exposure):
    """rfpt's PNG tone mapping (engine/io/image_io.cpp tonemap_channel): ACES fit, sRGB, 8 bits."""
    x = np.maximum(np.nan_to_num(rgb.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0), 0.0) * np.float32(exposure * 0.6)
    y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
    y = np.clip(y, 0.0, 1.0)
    s = np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1.0 / 2.4) - 0.055)
    return np.floor(np.clip(s, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def check_exr(path, what):
    if not os.path.exists(path):
        raise UsageError(f"{path}: {what}: no such file")
    if not os.path.isfile(path):
        raise UsageError(f"{path}: {what}: not a file")
    try:
        with open(path, "rb") as f:
            magic = f.read(4)
    except OSError as e:
        raise UsageError(f"{path}: {what}: cannot read ({e.strerror})")
    if magic != EXR_MAGIC:
        raise UsageError(f"{path}: {what}: not an OpenEXR file")


def read_exr(mods, path, what="image"):
    """Returns {channel name: (H, W) float32}; UsageError naming the file on failure."""
    check_exr(path, what)
    try:
        with mods["OpenEXR"].File(path, separate_channels=True) as f:
            return {k: v.pixels.astype(mods["numpy"].float32) for k, v in f.channels().items()}
    except UsageError:
        raise
    except Exception as e:
        raise UsageError(f"{path}: {what}: not a readable EXR ({str(e)[:120]})")


def rgb_of(mods, channels, prefix, path, names=("R", "G", "B")):
    np = mods["numpy"]
    keys = [prefix + c for c in names]
    missing = [k for k in keys if k not in channels]
    if missing:
        raise UsageError(f"{path}: EXR has no channel {', '.join(missing)}")
    return np.stack([channels[k] for k in keys], axis=-1)


def write_exr_rgb(mods, path, rgb):
    exr = mods["OpenEXR"]
    ch = {c: mods["numpy"].ascontiguousarray(rgb[..., i].astype("float32")) for i, c in enumerate("RGB")}
    def write(tmp):
        with exr.File({"compression": exr.ZIP_COMPRESSION, "type": exr.scanlineimage}, ch) as f:
            f.write(tmp)
    replace_atomically(path, write, suffix=".exr")


# ---------------------------------------------------------------------------------------------
# rfpt

def find_rfpt(args):
    for cand in (args.rfpt, os.environ.get("RFPT_BINARY"), os.path.join(REPO, "build", "rfpt")):
        if cand:
            if os.path.isfile(cand) and os.access(cand, os.X_OK):
                return os.path.abspath(cand)
            if cand == args.rfpt:
                raise UsageError(f"{cand}: --rfpt: not an executable file")
    raise UsageError("rfpt binary not found: pass --rfpt PATH or set RFPT_BINARY (or build build/rfpt)")


def run_rfpt(cmd):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return p, time.perf_counter() - t0


def last_error_line(text):
    lines = [l for l in text.strip().splitlines() if l.strip()]
    return lines[-1] if lines else "(no message)"


def render(args, rfpt, scene, size, out_exr, stats, method, budget_kind, budget, seed, aov=None, extra=()):
    cmd = [rfpt, "render", scene, "--out", out_exr, "--size", f"{size[0]}x{size[1]}", "--method", method,
           "--seed", str(seed), "--stats", stats, "--quiet", *extra]
    cmd += ["--seconds", repr(float(budget))] if budget_kind == "seconds" else ["--spp", str(int(budget))]
    if aov:
        cmd += ["--aov", aov]
    cmd += shlex.split(args.render_args)
    p, wall = run_rfpt(cmd)
    with_stats = None
    if p.returncode == 0:
        with open(stats) as f:
            with_stats = json.load(f)
    return p, wall, with_stats


def diff(rfpt, image, reference, flip_map=None):
    cmd = [rfpt, "diff", image, reference, "--metric", "relmse"]
    if flip_map:
        cmd += ["--flip-map", flip_map]
    p, _ = run_rfpt(cmd)
    if p.returncode != 0:
        raise UsageError(f"rfpt diff {image}: {last_error_line(p.stderr)}")
    first = p.stdout.strip().splitlines()[0]
    vals = dict(kv.split("=", 1) for kv in first.split())
    return {k: float(vals[k]) for k in METRICS} | {"nonfinite": int(vals.get("nonfinite", 0))}


# ---------------------------------------------------------------------------------------------
# Reference

def scene_digest(scene):
    """SHA-256 of the scene's content: the file and the external files a .gltf names."""
    h = hashlib.sha256()
    if scene.startswith("builtin:"):
        name = scene[len("builtin:"):]
        asset = os.path.join(REPO, "assets", name + ".gltf")
        h.update(scene.encode())
        if os.path.isfile(asset):
            with open(asset, "rb") as f:
                h.update(f.read())
        return h.hexdigest()
    with open(scene, "rb") as f:
        data = f.read()
    h.update(data)
    if scene.lower().endswith(".gltf"):
        try:
            doc = json.loads(data)
        except ValueError:
            doc = {}
        base = os.path.dirname(os.path.abspath(scene))
        for item in doc.get("buffers", []) + doc.get("images", []):
            uri = item.get("uri", "") if isinstance(item, dict) else ""
            if uri and not uri.startswith("data:"):
                path = os.path.join(base, uri)
                h.update(uri.encode())
                if os.path.isfile(path):
                    with open(path, "rb") as f:
                        h.update(f.read())
    return h.hexdigest()


def render_args_digest(render_args):
    """The extra render options, with the content of every file they name (an --env map)."""
    h = hashlib.sha256(render_args.encode())
    for word in shlex.split(render_args):
        if os.path.isfile(word):
            with open(word, "rb") as f:
                h.update(f.read())
    return h.hexdigest()


def cache_dir(args):
    if args.cache_dir:
        return os.path.abspath(args.cache_dir)
    base = os.environ.get("XDG_CACHE_HOME") or (os.path.join(os.path.expanduser("~"), ".cache") if os.path.expanduser("~") != "~" else "")
    if base:
        d = os.path.join(base, "rfpt")
        try:
            os.makedirs(d, exist_ok=True)
            if os.access(d, os.W_OK):
                return d
        except OSError:
            pass
    return os.path.join(os.path.dirname(os.path.abspath(args.out)), ".rfpt-cache")


def get_reference(args, mods, rfpt, size, out_dir):
    """Returns (path in out_dir, description)."""
    dst = os.path.join(out_dir, "reference.exr")
    if args.reference:
        ch = read_exr(mods, args.reference, "--reference")
        rgb = rgb_of(mods, ch, "", args.reference)
        h, w = rgb.shape[:2]
        if (w, h) != size:
            raise UsageError(f"{args.reference}: --reference is {w}x{h} but the renders are {size[0]}x{size[1]} (--size)")
        if os.path.abspath(args.reference) != os.path.abspath(dst):
            shutil.copyfile(args.reference, dst)
        return dst, f"given: {args.reference}"
    key_text = f"{CACHE_VERSION} scene={scene_digest(args.scene)} size={size[0]}x{size[1]} spp={args.reference_spp} " \
               f"seed={args.reference_seed} method=pt aov=variance render_args={render_args_digest(args.render_args)}"
    key = hashlib.sha256(key_text.encode()).hexdigest()[:32]
    cdir = cache_dir(args)
    os.makedirs(cdir, exist_ok=True)
    cached = os.path.join(cdir, f"reference_{key}.exr")
    desc = f"PT, {args.reference_spp} spp, seed {args.reference_seed}"
    if os.path.isfile(cached):
        try:
            ch = read_exr(mods, cached, "cached reference")
            ok = rgb_of(mods, ch, "", cached).shape[:2] == (size[1], size[0])
        except UsageError:
            ok = False
        if ok:
            log(args, f"reference from the cache: {cached}")
            shutil.copyfile(cached, dst)
            return dst, desc + f" (cached: {cached})"
    log(args, f"rendering the reference ({desc}, {size[0]}x{size[1]}) into {cached}")
    tmp = cached + f".tmp.{os.getpid()}.exr"
    stats = os.path.join(out_dir, "reference_stats.json")
    try:
        p, wall, st = render(args, rfpt, args.scene, size, tmp, stats, "pt", "spp", args.reference_spp, args.reference_seed,
                             aov="variance")
        if p.returncode != 0:
            raise (UsageError if p.returncode == 2 else DeviceFailure)(f"reference render: {last_error_line(p.stderr)}")
        os.replace(tmp, cached)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    with open(os.path.join(cdir, f"reference_{key}.txt"), "w") as f:
        f.write(key_text + f"\nscene={args.scene}\nwall_seconds={wall:.3f}\n")
    shutil.copyfile(cached, dst)
    return dst, desc + f", rendered in {wall:.1f} s (cached: {cached})"


# ---------------------------------------------------------------------------------------------
# OIDN

def oidn_filter(mods, dev, color, albedo=None, normal=None):
    """OIDN's RT filter (hdr, quality high) on float32 RGB arrays on a committed device; the guides
    are optional. Non-finite and negative colour is zeroed first (OIDN expects neither)."""
    np, oidn = mods["numpy"], mods["pyoidn"]
    color = np.ascontiguousarray(np.maximum(np.nan_to_num(color, nan=0.0, posinf=0.0, neginf=0.0), 0.0))
    images = [(oidn.OIDN_IMAGE_COLOR, color)]
    if albedo is not None:
        images.append((oidn.OIDN_IMAGE_ALBEDO, np.ascontiguousarray(np.clip(albedo, 0.0, 1.0))))
    if normal is not None:
        images.append((oidn.OIDN_IMAGE_NORMAL, np.ascontiguousarray(np.clip(normal, -1.0, 1.0))))
    output = np.empty_like(color)
    flt = oidn.Filter(dev, oidn.OIDN_FILTER_TYPE_RT)
    try:
        for kind, img in images + [(oidn.OIDN_IMAGE_OUTPUT, output)]:
            flt.set_image(kind, img, oidn.OIDN_FORMAT_FLOAT3)
        flt.set_bool("hdr", True)
        flt.set_quality(oidn.OIDN_QUALITY_HIGH)
        flt.commit()
        flt.execute()
        err = dev.get_error()
        if err:
            raise DeviceFailure(f"OIDN: {err}")
    finally:
        flt.release()
    return output


def oidn_denoise(mods, in_exr, out_exr):
    """Denoises the RGB of in_exr with its albedo and normal layers; a cold OIDN device each time."""
    oidn = mods["pyoidn"]
    ch = read_exr(mods, in_exr, "OIDN input")
    dev = oidn.Device(oidn.OIDN_DEVICE_TYPE_CPU)
    try:
        dev.commit()
        output = oidn_filter(mods, dev, rgb_of(mods, ch, "", in_exr), rgb_of(mods, ch, "albedo.", in_exr),
                             rgb_of(mods, ch, "normal.", in_exr, ("X", "Y", "Z")))
    finally:
        dev.release()
    write_exr_rgb(mods, out_exr, output)


# ---------------------------------------------------------------------------------------------
# Crops

def error_map(np, img, ref):
    d = np.nan_to_num(((img - ref) ** 2 / (ref ** 2 + 0.01)).mean(axis=-1), nan=0.0, posinf=0.0, neginf=0.0)
    return d


def pick_regions(np, err, n, size):
    """Greedy: the n non-overlapping size x size windows of the largest summed error."""
    h, w = err.shape
    c = np.zeros((h + 1, w + 1))
    c[1:, 1:] = err.cumsum(0).cumsum(1)
    sums = c[size:, size:] - c[:-size, size:] - c[size:, :-size] + c[:-size, :-size]  # (h-size+1, w-size+1)
    taken = []
    sums = sums.copy()
    for _ in range(n):
        if not np.isfinite(sums).any() or np.nanmax(sums) == -np.inf:
            break
        y, x = np.unravel_index(np.argmax(sums), sums.shape)
        if sums[y, x] == -np.inf:
            break
        taken.append((int(x), int(y), float(sums[y, x]) / (size * size)))
        y0, x0 = max(0, y - size + 1), max(0, x - size + 1)
        sums[y0:y + size, x0:x + size] = -np.inf
    return taken


def crop_strip(np, tiles, magnify, gap=4):
    mags = [np.repeat(np.repeat(t, magnify, axis=0), magnify, axis=1) for t in tiles]
    h = mags[0].shape[0]
    sep = np.full((h, gap, 3), 255, np.uint8)
    parts = []
    for i, m in enumerate(mags):
        if i:
            parts.append(sep)
        parts.append(m)
    return np.concatenate(parts, axis=1)


def outline(np, rgb8, regions, size):
    img = rgb8.copy()
    colours = [(255, 64, 64), (64, 255, 64), (64, 160, 255), (255, 255, 64), (255, 64, 255), (64, 255, 255)]
    for k, (x, y, _) in enumerate(regions):
        col = colours[k % len(colours)]
        x1, y1 = x + size - 1, y + size - 1
        img[y, x:x1 + 1] = col
        img[y1, x:x1 + 1] = col
        img[y:y1 + 1, x] = col
        img[y:y1 + 1, x1] = col
    return img


# ---------------------------------------------------------------------------------------------
# Plot and report

def fmt_budget(kind, b):
    return f"{b:g} s" if kind == "seconds" else f"{int(b)} spp"


def budget_tag(kind, b):
    return (f"t{b:g}" if kind == "seconds" else f"spp{int(b)}").replace(".", "p")


def plot(mods, rows, methods, path, title):
    plt = mods["matplotlib"].pyplot if hasattr(mods["matplotlib"], "pyplot") else __import__("matplotlib.pyplot").pyplot
    ticker = __import__("matplotlib.ticker").ticker
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), dpi=100)
    markers = "osD^vP*X"
    label = ticker.FuncFormatter(lambda v, _: f"{v:g}")
    for ax, metric in zip(axes.flat, METRICS):
        values = []
        for k, m in enumerate(methods):
            pts = sorted((r["budget"], r["seconds"], r[metric]) for r in rows if r["method"] == m)  # in budget order
            if not pts:
                continue
            xs = [p[1] for p in pts]
            ys = [max(p[2], 1e-12) for p in pts]
            values.append((xs, ys))
            ax.plot(xs, ys, marker=markers[k % len(markers)], label=m)
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis, idx in ((ax.xaxis, 0), (ax.yaxis, 1)):
            flat = [v for pair in values for v in pair[idx]]
            narrow = bool(flat) and max(flat) / min(flat) < 20.0
            axis.set_major_formatter(label)
            axis.set_minor_locator(ticker.LogLocator(base=10.0, subs=(2.0, 5.0) if narrow else (), numticks=12))
            axis.set_minor_formatter(label if narrow else ticker.NullFormatter())
        ax.set_xlabel("wall time per run, s (log)")
        ax.set_ylabel(METRIC_LABELS[metric] + " (log)")
        ax.set_title(METRIC_LABELS[metric])
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    write_atomically(path, buf.getvalue())


def write_csv(rows, path, regions=()):
    cols = ["scene", "method", "budget", "spp", "seconds", "relmse", "mse", "smape", "flip",
            "budget_kind", "render_seconds", "denoise_seconds", "nonfinite", "load1", "ref_relmse_floor", "image"]
    cols += [f"{name}_{m}" for name in regions for m in METRICS]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([r["scene"], r["method"], f"{r['budget']:g}", r["spp"], f"{r['seconds']:.4f}"]
                   + [f"{r[m]:.6g}" for m in METRICS]
                   + [r["budget_kind"], f"{r['render_seconds']:.4f}", f"{r['denoise_seconds']:.4f}", r["nonfinite"], f"{r['load1']:.2f}",
                      "" if r.get("ref_relmse_floor") is None else f"{r['ref_relmse_floor']:.4g}", r["image"]]
                   + [f"{r[f'{name}_{m}']:.6g}" for name in regions for m in METRICS])
    write_atomically(path, buf.getvalue(), "w")


def winners(rows, budgets, metric="relmse"):
    out = {}
    for b in budgets:
        cand = [r for r in rows if r["budget"] == b]
        if cand:
            out[b] = min(cand, key=lambda r: r[metric])["method"]
    return out


def write_html(path, ctx):
    e = html.escape
    rows, methods, budgets, kind = ctx["rows"], ctx["methods"], ctx["budgets"], ctx["budget_kind"]
    h = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
         f"<title>rfpt compare: {e(ctx['scene'])}</title>",
         "<style>body{font-family:sans-serif;margin:1.5em;max-width:1400px}table{border-collapse:collapse}"
         "td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}th{background:#eee}"
         "td.l,th.l{text-align:left}.best{font-weight:bold;background:#e6f4e6}img.px{image-rendering:pixelated}"
         ".warn{color:#a00}figure{display:inline-block;margin:4px}</style></head><body>",
         f"<h1>rfpt compare: {e(ctx['scene'])}</h1>",
         "<ul>",
         f"<li>size {ctx['size'][0]}x{ctx['size'][1]}, budgets {e(', '.join(fmt_budget(kind, b) for b in budgets))}, "
         f"seed {ctx['seed']}</li>",
         f"<li>reference: <a href=\"reference.exr\">reference.exr</a> ({e(ctx['reference_desc'])}); "
         + (f"its own noise (from its variance AOV) adds about {ctx['floor']:.3g} to every relMSE</li>" if ctx["floor"] is not None
            else "its noise is unknown (no variance layer)</li>"),
         f"<li>device: {e(ctx['device'])}; rfpt: {e(ctx['rfpt'])}; {e(ctx['date'])}</li>",
         "<li>seconds = wall time of the whole run from a cold start (process start, scene load, render, EXR write; "
         "oidn adds the denoiser's time); metrics from <code>rfpt diff</code></li>",
         f"<li>1-minute load average at the runs' starts: {min(r['load1'] for r in rows):.2f} to "
         f"{max(r['load1'] for r in rows):.2f} on {os.cpu_count()} CPUs (other work slows the renders down)</li>",
         "<li><a href=\"metrics.csv\">metrics.csv</a></li>", "</ul>"]
    for m, why in ctx["unavailable"].items():
        h.append(f"<p class=\"warn\">method <b>{e(m)}</b> is unavailable: {e(why)}</p>")
    h.append("<h2>Error against time</h2><img src=\"error_vs_time.png\" alt=\"error against wall time, log-log\">")
    # Table: rows methods x budgets.
    win = {metric: winners(rows, budgets, metric) for metric in METRICS}
    h.append("<h2>Metrics</h2><table><tr><th class=\"l\">method</th><th>budget</th><th>spp</th><th>seconds</th>"
             + "".join(f"<th>{e(METRIC_LABELS[m])}</th>" for m in METRICS) + "<th class=\"l\">image</th></tr>")
    for r in rows:
        cells = "".join(f"<td class=\"{'best' if win[m].get(r['budget']) == r['method'] else ''}\">{r[m]:.4g}</td>" for m in METRICS)
        h.append(f"<tr><td class=\"l\">{e(r['method'])}</td><td>{e(fmt_budget(kind, r['budget']))}</td><td>{r['spp']}</td>"
                 f"<td>{r['seconds']:.2f}</td>{cells}<td class=\"l\"><a href=\"{e(r['image'])}\">exr</a> "
                 f"<a href=\"{e(r['png'])}\">png</a></td></tr>")
    h.append("</table><p>Bold: the lowest error at that budget.</p>")
    if ctx["regions"]:
        h.append(f"<h2>Regions of most error</h2><p>{len(ctx['regions'])} regions of {ctx['crop_size']}x{ctx['crop_size']} "
                 f"pixels with the largest relMSE summed over the methods at {e(fmt_budget(kind, budgets[-1]))}, "
                 f"magnified {ctx['magnify']}x (nearest). Left to right: {e(' | '.join(['reference'] + ctx['crop_methods']))}.</p>")
        h.append("<figure><img class=\"px\" src=\"crops/regions.png\" alt=\"regions on the reference\" width=\""
                 f"{ctx['size'][0] * 2}\"><figcaption>regions on the reference</figcaption></figure><br>")
        for k, (x, y, v) in enumerate(ctx["regions"]):
            h.append(f"<figure><img class=\"px\" src=\"crops/region{k + 1}.png\" alt=\"region {k + 1}\">"
                     f"<figcaption>region {k + 1}: x {x}, y {y} (mean relMSE {v:.3g})</figcaption></figure><br>")
    h.append("<h2>Images</h2><table><tr><th class=\"l\">method</th>"
             + "".join(f"<th>{e(fmt_budget(kind, b))}</th>" for b in budgets) + "</tr>")
    h.append(f"<tr><td class=\"l\">reference</td><td colspan=\"{len(budgets)}\" class=\"l\"><a href=\"reference.exr\">"
             f"<img src=\"reference.png\" alt=\"reference\"></a></td></tr>")
    thumb = min(ctx["size"][0], 256)
    for m in ctx["ran_methods"]:
        h.append(f"<tr><td class=\"l\">{e(m)}</td>")
        for b in budgets:
            r = next((r for r in rows if r["method"] == m and r["budget"] == b), None)
            if r is None:
                h.append("<td>-</td>")
            else:
                h.append(f"<td><a href=\"{e(r['image'])}\"><img src=\"{e(r['png'])}\" width=\"{thumb}\" "
                         f"alt=\"{e(m)} {e(fmt_budget(kind, b))}\"></a><br>{r['spp']} spp, {r['seconds']:.2f} s</td>")
        h.append("</tr>")
    h.append("</table>")
    if ctx["flip_maps"]:
        h.append(f"<h2>FLIP error maps at {e(fmt_budget(kind, budgets[-1]))}</h2>")
        for m, (png, exr) in ctx["flip_maps"].items():
            h.append(f"<figure><a href=\"{e(exr)}\"><img src=\"{e(png)}\" width=\"{thumb}\" alt=\"FLIP {e(m)}\"></a>"
                     f"<figcaption>{e(m)}</figcaption></figure>")
    h.append("</body></html>")
    write_atomically(path, "\n".join(h) + "\n", "w")


# ---------------------------------------------------------------------------------------------

def run(argv):
    args = make_parser().parse_args(argv)
    methods, variants = [], {}  # variants: label -> (method, extra render arguments)
    builtin_variants = {"pt+oidn": ("pt", ["--denoise", "oidn"]), "rf+oidn": ("rf", ["--denoise", "oidn"]),
                        "rf+oidn-clean": ("rf", ["--denoise", "oidn", "--denoise-aux", "clean"])}
    for entry in (m.strip() for m in args.methods.split(",")):
        if not entry:
            continue
        label, sep, spec = entry.partition("=")
        label = label.strip()
        if sep:
            words = shlex.split(spec)
            if not words or not re.fullmatch(r"[a-z0-9_-]+", words[0]) or words[0] == "oidn":
                raise UsageError(f"--methods: variant '{entry}' needs the form LABEL=METHOD [ARGS...] with METHOD an rfpt render --method")
            variants[label] = (words[0], words[1:])
        elif label in builtin_variants:
            variants[label] = builtin_variants[label]
        methods.append(label)
    if not methods:
        raise UsageError("--methods needs at least one method")
    if len(set(methods)) != len(methods):
        raise UsageError(f"--methods: a method repeats in '{args.methods}'")
    for m in methods:
        if not re.fullmatch(r"[a-z0-9_+-]+", m):
            raise UsageError(f"--methods: bad method name '{m}'")
    if args.seconds is not None:
        kind, budgets = "seconds", parse_list(args.seconds, "--seconds", float)
    else:
        kind, budgets = "spp", parse_list(args.spp, "--spp", int)
    if args.reference_spp < 1:
        raise UsageError("--reference-spp must be at least 1")
    if args.crops < 0 or args.crop_size < 1 or args.magnify < 1:
        raise UsageError("--crops must be >= 0, --crop-size and --magnify >= 1")
    if not (args.exposure > 0):
        raise UsageError("--exposure must be positive")
    if not args.scene.startswith("builtin:"):
        if not os.path.isfile(args.scene):
            raise UsageError(f"{args.scene}: scene: no such file")
    mods = import_modules("oidn" in methods)
    np = mods["numpy"]
    import matplotlib.pyplot  # noqa: F401  (after use("Agg"))
    rfpt = find_rfpt(args)

    out_dir = os.path.abspath(args.out)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise UsageError(f"{args.out}: --out exists and is not a folder")
    # The reference decides the default size, and is checked before anything is rendered.
    if args.size:
        size = parse_size(args.size)
    elif args.reference:
        ch = read_exr(mods, args.reference, "--reference")
        rgb = rgb_of(mods, ch, "", args.reference)
        size = (rgb.shape[1], rgb.shape[0])
    else:
        size = (256, 256)
    if args.reference:
        ch = read_exr(mods, args.reference, "--reference")
        h, w = rgb_of(mods, ch, "", args.reference).shape[:2]
        if (w, h) != size:
            raise UsageError(f"{args.reference}: --reference is {w}x{h} but the renders are {size[0]}x{size[1]} (--size)")
    regions_named = parse_regions(args.region, size)
    for sub in ("", "images", "crops") + (("regions",) if regions_named else ()):
        os.makedirs(os.path.join(out_dir, sub), exist_ok=True)

    ref_path, ref_desc = get_reference(args, mods, rfpt, size, out_dir)
    ref_channels = read_exr(mods, ref_path, "reference")
    ref = rgb_of(mods, ref_channels, "", ref_path)
    # The reference's own noise: its variance of the mean, where it has one (a rendered reference
    # does), adds about mean(var / (ref^2 + 0.01)) to every relMSE.
    floor = None
    if all(f"variance.{c}" in ref_channels for c in "RGB"):
        var = rgb_of(mods, ref_channels, "variance.", ref_path)
        q = var / (ref.astype(np.float64) ** 2 + 0.01)
        q = q[np.isfinite(q)]
        floor = float(q.mean()) if q.size else None
    if floor is not None:
        log(args, f"the reference's noise adds about {floor:.3g} to every relMSE")
    write_atomically(os.path.join(out_dir, "reference.png"), png_bytes(tonemap(np, ref, args.exposure)))
    # Named crops are measured by the same `rfpt diff` on cropped EXRs (FLIP's filters then see
    # the crop's own border, as on any image of that size).
    region_refs = {}
    for name, x, y, w, h in regions_named:
        region_refs[name] = os.path.join(out_dir, "regions", f"reference_{name}.exr")
        write_exr_rgb(mods, region_refs[name], ref[y:y + h, x:x + w])

    rows, unavailable, device = [], {}, "?"
    ran_methods = []
    # Budget-major order (every method at the smallest budget, then the next), so that a change in
    # the machine's load affects all methods alike rather than one method's whole series.
    for b in budgets:
        for m in methods:
            if m in unavailable:
                continue
            tag = f"{m}_{budget_tag(kind, b)}"
            exr = os.path.join(out_dir, "images", tag + ".exr")
            stats = os.path.join(out_dir, "images", tag + ".json")
            denoise_s = 0.0
            load1 = os.getloadavg()[0]  # other work on the machine distorts wall times: recorded per run
            if m == "oidn":
                noisy = os.path.join(out_dir, "images", tag + "_input.exr")
                p, wall, st = render(args, rfpt, args.scene, size, noisy, stats, "pt", kind, b, args.seed, aov="albedo,normal")
            else:
                method, extra = variants.get(m, (m, []))
                p, wall, st = render(args, rfpt, args.scene, size, exr, stats, method, kind, b, args.seed, extra=extra)
            if p.returncode == 2 and ("--method" in p.stderr or "Open Image Denoise not found" in p.stderr):
                unavailable[m] = last_error_line(p.stderr)
                log(args, f"method '{m}' is unavailable, skipped: {unavailable[m]}")
                continue
            if p.returncode != 0:
                msg = f"{m} at {fmt_budget(kind, b)}: rfpt render failed (exit {p.returncode}): {last_error_line(p.stderr)}"
                raise (UsageError if p.returncode == 2 else DeviceFailure)(msg)
            if m == "oidn":
                t0 = time.perf_counter()
                oidn_denoise(mods, noisy, exr)
                denoise_s = time.perf_counter() - t0
            device = st.get("device", device)
            met = diff(rfpt, exr, ref_path)
            img = rgb_of(mods, read_exr(mods, exr), "", exr)
            for name, x, y, w, h in regions_named:
                crop = os.path.join(out_dir, "regions", f"{tag}_{name}.exr")
                write_exr_rgb(mods, crop, img[y:y + h, x:x + w])
                met |= {f"{name}_{k}": v for k, v in diff(rfpt, crop, region_refs[name]).items() if k in METRICS}
            png = os.path.join(out_dir, "images", tag + ".png")
            write_atomically(png, png_bytes(tonemap(np, img, args.exposure)))
            row = {"scene": args.scene, "method": m, "budget": b, "budget_kind": kind, "spp": int(st["spp"]),
                   "seconds": wall + denoise_s, "render_seconds": float(st["wall_seconds"]), "denoise_seconds": denoise_s,
                   "image": os.path.relpath(exr, out_dir), "png": os.path.relpath(png, out_dir), "load1": load1, **met}
            rows.append(row)
            if m not in ran_methods:
                ran_methods.append(m)
            log(args, f"{m:>7} {fmt_budget(kind, b):>8}: {row['spp']:5d} spp, {row['seconds']:6.2f} s"
                      f"{f' (denoise {denoise_s:.2f} s)' if m == 'oidn' else ''}, relMSE {met['relmse']:.4g}, "
                      f"SMAPE {met['smape']:.4g}, FLIP {met['flip']:.4g}")
    rows.sort(key=lambda r: (methods.index(r["method"]), r["budget"]))
    ran_methods = [m for m in methods if m in ran_methods]
    if not rows:
        raise UsageError("no method could run: " + "; ".join(f"{k}: {v}" for k, v in unavailable.items()))

    for r in rows:
        r["ref_relmse_floor"] = floor
    write_csv(rows, os.path.join(out_dir, "metrics.csv"), [r[0] for r in regions_named])
    plot(mods, rows, ran_methods, os.path.join(out_dir, "error_vs_time.png"),
         f"{args.scene}, {size[0]}x{size[1]}: error against wall time")

    # FLIP maps and crops at the largest budget.
    last = [r for r in rows if r["budget"] == budgets[-1]]
    cmap = mods["matplotlib"].colormaps["magma"]
    flip_maps, err_sum, tiles_src = {}, np.zeros((size[1], size[0])), []
    for r in last:
        fexr = os.path.join(out_dir, "images", f"flip_{r['method']}_{budget_tag(kind, r['budget'])}.exr")
        diff(rfpt, os.path.join(out_dir, r["image"]), ref_path, flip_map=fexr)
        fmap = read_exr(mods, fexr, "FLIP map")["Y"]
        fpng = fexr[:-4] + ".png"
        write_atomically(fpng, png_bytes((np.asarray(cmap(np.clip(fmap, 0, 1)))[..., :3] * 255 + 0.5).astype(np.uint8)))
        flip_maps[r["method"]] = (os.path.relpath(fpng, out_dir), os.path.relpath(fexr, out_dir))
        img = rgb_of(mods, read_exr(mods, os.path.join(out_dir, r["image"])), "", r["image"])
        err_sum += error_map(np, img, ref)
        tiles_src.append((r["method"], img))
    crop_size = max(1, min(args.crop_size, size[0] // 4, size[1] // 4))
    regions = pick_regions(np, err_sum, args.crops, crop_size) if args.crops and tiles_src else []
    ref8 = tonemap(np, ref, args.exposure)
    for k, (x, y, _) in enumerate(regions):
        tiles = [ref8[y:y + crop_size, x:x + crop_size]]
        tiles += [tonemap(np, img[y:y + crop_size, x:x + crop_size], args.exposure) for _, img in tiles_src]
        write_atomically(os.path.join(out_dir, "crops", f"region{k + 1}.png"), png_bytes(crop_strip(np, tiles, args.magnify)))
    if regions:
        write_atomically(os.path.join(out_dir, "crops", "regions.png"), png_bytes(outline(np, ref8, regions, crop_size)))

    write_html(os.path.join(out_dir, "index.html"), {
        "scene": args.scene, "size": size, "budgets": budgets, "budget_kind": kind, "seed": args.seed, "rows": rows,
        "methods": methods, "ran_methods": ran_methods, "unavailable": unavailable, "reference_desc": ref_desc,
        "device": device, "rfpt": rfpt, "date": time.strftime("%Y-%m-%d %H:%M:%S"), "regions": regions,
        "crop_size": crop_size, "magnify": args.magnify, "crop_methods": [m for m, _ in tiles_src], "flip_maps": flip_maps,
        "floor": floor})

    # Summary on stdout: relMSE per method and budget, and the winner of each budget.
    print(f"scene {args.scene} {size[0]}x{size[1]}, relMSE (eps 0.01); seconds = measured wall time")
    print("method  " + "".join(f"{fmt_budget(kind, b):>18}" for b in budgets))
    for m in ran_methods:
        cells = []
        for b in budgets:
            r = next((r for r in rows if r["method"] == m and r["budget"] == b), None)
            cells.append(f"{r['relmse']:.4g} ({r['seconds']:.2f}s)" if r else "-")
        print(f"{m:<8}" + "".join(f"{c:>18}" for c in cells))
    win = winners(rows, budgets)
    print("lowest  " + "".join(f"{win.get(b, '-'):>18}" for b in budgets))
    for name, x, y, w, h in regions_named:
        print(f"region {name} ({w}x{h} at {x},{y}): relMSE / FLIP")
        for m in ran_methods:
            cells = []
            for b in budgets:
                r = next((r for r in rows if r["method"] == m and r["budget"] == b), None)
                cells.append(f"{r[name + '_relmse']:.4g} / {r[name + '_flip']:.3f}" if r else "-")
            print(f"{m:<8}" + "".join(f"{c:>18}" for c in cells))
    if floor is not None:
        print(f"(the reference's own noise adds about {floor:.3g} to every relMSE)")
    for m, why in unavailable.items():
        print(f"unavailable: {m}: {why}")
    print(f"wrote {out_dir}/index.html")
    return 0


def main(argv=None):
    try:
        return run(sys.argv[1:] if argv is None else argv)
    except UsageError as e:
        print(f"rfpt compare: error: {e}", file=sys.stderr)
        return 2
    except DeviceFailure as e:
        print(f"rfpt compare: device error: {e}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
