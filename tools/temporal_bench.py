#!/usr/bin/env python3
"""Temporal reuse under camera motion: error per frame along a camera path, per method.

    python3 tools/temporal_bench.py --path assets/paths/orbit.path --out DIR \
        [SCENE] [--size 128x128] [--frames 64] [--reference-spp 1024] [--configs LIST]

For every frame K of the path a path-traced reference is rendered (`rfpt render --camera-path F
--path-frame K`, cached, one per distinct pose); every config runs once through the viewer
(`xvfb-run -a rfpt view --frames N --camera-path F --record DIR`), which writes each displayed
frame's linear image; each recorded frame is compared with its reference by `rfpt diff` (relMSE,
eps 0.01, and HDR-FLIP: engine/io/metrics.cpp). GPU ms per frame come from the view's summary line.

Writes into DIR: metrics.csv (config, frame, relmse, flip), summary.csv, summary.md,
error_per_frame.png, frames.png (a filmstrip), frames/CONFIG/frame_NNNN.exr, references/frame_NNNN.exr.
Exit codes: 0 (the target's verdict does not change it), 2 bad input or usage, 3 a run failed.
"""
import argparse
import hashlib
import os
import re
import shlex
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import camera_path_poses as cpp  # noqa: E402
import rfpt_compare as rc  # noqa: E402  (EXR I/O, scene digest, cache folder, finding rfpt)
import temporal_report as report  # noqa: E402

UsageError, DeviceFailure = rc.UsageError, rc.DeviceFailure
CACHE_VERSION = "rfpt-temporal-reference-v1"

# name: (view --method, extra view options). "oidn" denoises pt_reset's frames instead of running.
CONFIGS = {
    "rf_reset": ("rf", ["--temporal", "off"]),
    "rf_temporal": ("rf", ["--temporal", "on"]),
    "rf_temporal_records4": ("rf", ["--temporal", "on", "--temporal-records", "4"]),
    "rf_temporal_direct": ("rf", ["--temporal", "on", "--rf-direct"]),
    "rf_reset_direct": ("rf", ["--temporal", "off", "--rf-direct"]),
    "rf_temporal_history1": ("rf", ["--temporal", "on", "--temporal-records", "4", "--temporal-history", "1"]),
    "rf_temporal_history8": ("rf", ["--temporal", "on", "--temporal-history", "8"]),
    "rf_temporal_history16": ("rf", ["--temporal", "on", "--temporal-history", "16"]),
    "pt_temporal": ("pt", ["--temporal", "on"]),
    "atrous_temporal": ("atrous", ["--temporal", "on"]),
    "atrous_reset": ("atrous", ["--temporal", "off"]),
    "pt_reset": ("pt", ["--temporal", "off"]),
    "oidn_reset": None,
}
DEFAULT_CONFIGS = ",".join(CONFIGS)


def log(args, msg):
    if not args.quiet:
        print(f"temporal_bench: {msg}", file=sys.stderr, flush=True)


def make_parser():
    p = rc.Parser(prog="temporal_bench.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scene", nargs="?", default="builtin:cornell", help="scene (default builtin:cornell)")
    p.add_argument("--path", required=True, help="camera path file (engine/camera/camera_path.h)")
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument("--size", default="128x128", help="WxH (default 128x128)")
    p.add_argument("--frames", type=int, default=64, help="frames along the path (default 64)")
    p.add_argument("--configs", default=DEFAULT_CONFIGS, help=f"comma-separated, of {DEFAULT_CONFIGS}")
    p.add_argument("--seed", type=int, default=0, help="the configs' seed (default 0)")
    p.add_argument("--reference-spp", type=int, default=1024, help="PT spp per reference frame (default 1024)")
    p.add_argument("--reference-seed", type=int, default=1000003,
                   help="seed of the references (default 1000003, not the configs' so their noise is independent)")
    p.add_argument("--reference-via", choices=("render", "view"), default="render",
                   help="render: rfpt render --path-frame K (default); view: accumulate --reference-spp frames "
                        "in rfpt view at the frame's pose (a one-key path; the viewer's screenshot equals "
                        "rfpt render's image), for builds without --path-frame")
    p.add_argument("--oidn-guides", choices=("render", "none"), default="render",
                   help="oidn_reset's albedo/normal when the recording has none: render (rfpt render --path-frame "
                        "at the frame's spp and seed, default) or none (colour only)")
    p.add_argument("--cache-dir", help="reference cache (default $XDG_CACHE_HOME/rfpt or ~/.cache/rfpt)")
    p.add_argument("--view-args", default="", help="extra options for every rfpt view run")
    p.add_argument("--rfpt", help="rfpt binary (default $RFPT_BINARY, else build/rfpt)")
    p.add_argument("--no-xvfb", action="store_true", help="run rfpt view on the current display instead of xvfb-run -a")
    p.add_argument("--quiet", action="store_true")
    return p


def check_args(args):
    args.size_wh = rc.parse_size(args.size)
    if args.frames < 1:
        raise UsageError("--frames must be at least 1")
    if args.reference_spp < 1:
        raise UsageError("--reference-spp must be at least 1")
    args.config_list = [c.strip() for c in args.configs.split(",") if c.strip()]
    unknown = [c for c in args.config_list if c not in CONFIGS]
    if unknown or not args.config_list:
        raise UsageError(f"--configs: unknown {', '.join(unknown) or '(empty)'}; known: {DEFAULT_CONFIGS}")
    if "oidn_reset" in args.config_list and "pt_reset" not in args.config_list:
        raise UsageError("--configs: oidn_reset denoises pt_reset's frames, so it needs pt_reset too")
    if not os.path.isfile(args.path):
        raise UsageError(f"{args.path}: --path: no such file")
    with open(args.path, "rb") as f:
        args.path_bytes = f.read()
    try:
        args.keys = cpp.parse(args.path_bytes.decode(), args.path)
    except (cpp.PathError, UnicodeDecodeError) as e:
        raise UsageError(str(e))
    if not args.scene.startswith("builtin:") and not os.path.isfile(args.scene):
        raise UsageError(f"{args.scene}: no such scene file")


def run(cmd):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return p, time.perf_counter() - t0


def check_failure(p, what):
    if p.returncode != 0:
        kind = UsageError if p.returncode == 2 else DeviceFailure
        raise kind(f"{what} (exit {p.returncode}): {rc.last_error_line(p.stderr + p.stdout)}")


def require_options(rfpt, command, options):
    p, _ = run([rfpt, command, "--help"])
    text = p.stdout + p.stderr
    missing = [o for o in options if o not in text]
    if missing:
        raise UsageError(f"{rfpt} {command} has no {', '.join(missing)} (this build predates it)")


def view_prefix(args):
    if args.no_xvfb:
        return []
    xvfb = shutil.which("xvfb-run")
    if not xvfb:
        raise UsageError("xvfb-run not found (Debian package xvfb; or pass --no-xvfb on a machine with a display)")
    return [xvfb, "-a"]


# ---------------------------------------------------------------------------------------------
# References

def reference_dir(args):
    key_text = (f"{CACHE_VERSION} scene={rc.scene_digest(args.scene)} path={hashlib.sha256(args.path_bytes).hexdigest()} "
                f"size={args.size} spp={args.reference_spp} seed={args.reference_seed} via={args.reference_via}")
    key = hashlib.sha256(key_text.encode()).hexdigest()[:24]
    d = os.path.join(rc.cache_dir(args), f"temporal_refs_{key}")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "key.txt"), "w") as f:
        f.write(key_text + f"\nscene={args.scene}\npath={args.path}\n")
    return d


def render_reference(args, rfpt, frame, dst):
    common = ["--size", args.size, "--method", "pt", "--seed", str(args.reference_seed), "--quiet"]
    if args.reference_via == "render":
        cmd = [rfpt, "render", args.scene, "--camera-path", args.path, "--path-frame", str(frame),
               "--spp", str(args.reference_spp), "--aov", "variance", "--out", dst] + common
        p, wall = run(cmd)
        check_failure(p, f"reference of frame {frame}")
        return wall
    one = dst + ".path"
    with open(one, "w") as f:
        f.write(cpp.one_key_line(args.keys, frame) + "\n")
    shot = dst[:-len(".exr")]
    cmd = view_prefix(args) + [rfpt, "view", args.scene, "--camera-path", one, "--frames", str(args.reference_spp),
                               "--no-hud", "--screenshot", shot] + common
    p, wall = run(cmd)
    os.unlink(one)
    check_failure(p, f"reference of frame {frame} (rfpt view)")
    if os.path.exists(shot + ".png"):
        os.unlink(shot + ".png")
    return wall


def references(args, rfpt):
    """Per frame the path of its reference EXR; one render per distinct pose."""
    cdir = reference_dir(args)
    out = os.path.join(args.out, "references")
    os.makedirs(out, exist_ok=True)
    by_pose, paths = {}, []
    for k in range(args.frames):
        sig = cpp.signature(args.keys, k)
        if sig not in by_pose:
            cached = os.path.join(cdir, f"frame_{k:04d}.exr")
            if not os.path.isfile(cached):
                tmp = cached[:-4] + f".tmp{os.getpid()}.exr"
                wall = render_reference(args, rfpt, k, tmp)
                os.replace(tmp, cached)
                log(args, f"reference frame {k}: {wall:.1f} s ({args.reference_spp} spp)")
            by_pose[sig] = cached
        dst = os.path.join(out, f"frame_{k:04d}.exr")
        shutil.copyfile(by_pose[sig], dst)
        paths.append(dst)
    log(args, f"{len(by_pose)} distinct poses in {args.frames} frames; references in {cdir}")
    return paths, cdir


def reference_floor(args, ref_paths):
    """mean(var / (ref^2 + 0.01)): about what the reference's own noise adds to each relMSE."""
    np = args.mods["numpy"]
    floors = []
    for path in ref_paths:
        ch = rc.read_exr(args.mods, path, "reference")
        if "variance.R" not in ch:
            floors.append(float("nan"))
            continue
        ref = rc.rgb_of(args.mods, ch, "", path)
        var = rc.rgb_of(args.mods, ch, "variance.", path)
        floors.append(float(np.mean(var / (ref ** 2 + 0.01))))
    return floors


# ---------------------------------------------------------------------------------------------
# Configs

SUMMARY_RE = re.compile(r"^view: (\d+) frames, ([0-9.]+) fps, ([0-9.]+) ms/frame, (.*)$", re.M)
PASS_RE = re.compile(r"([a-z_]+) ([0-9.]+) ms")


def parse_summary(stdout, name):
    m = SUMMARY_RE.search(stdout)
    if not m:
        raise DeviceFailure(f"{name}: no summary line in rfpt view's output: {stdout.strip()[-200:]}")
    passes = {k: float(v) for k, v in PASS_RE.findall(m.group(4).split("(")[0])}
    return {"frames": int(m.group(1)), "fps": float(m.group(2)), "wall_ms": float(m.group(3)), "passes": passes,
            "line": m.group(0)}


def run_config(args, rfpt, name):
    method, extra = CONFIGS[name]
    rec = os.path.join(args.out, "frames", name)
    if os.path.isdir(rec):
        shutil.rmtree(rec)
    os.makedirs(rec)
    cmd = view_prefix(args) + [rfpt, "view", args.scene, "--size", args.size, "--frames", str(args.frames),
                               "--camera-path", args.path, "--record", rec, "--no-hud", "--quiet",
                               "--seed", str(args.seed), "--method", method] + extra + shlex.split(args.view_args)
    log(args, f"{name}: {' '.join(cmd)}")
    p, wall = run(cmd)
    check_failure(p, f"config {name}")
    frames = [os.path.join(rec, f"frame_{k:04d}.exr") for k in range(args.frames)]
    missing = [f for f in frames if not os.path.isfile(f)]
    if missing:
        raise DeviceFailure(f"config {name}: rfpt view wrote {args.frames - len(missing)} of {args.frames} frames "
                            f"(first missing: {missing[0]})")
    summary = parse_summary(p.stdout, name)
    summary["command"] = cmd
    summary["process_s"] = wall
    return frames, summary


def samples_in_frame(args, frame):
    """Samples per pixel a reset-on-move frame has accumulated: frames since its pose began."""
    sig = cpp.signature(args.keys, frame)
    first = frame
    while first > 0 and cpp.signature(args.keys, first - 1) == sig:
        first -= 1
    return frame - first + 1


def oidn_guides(args, rfpt, src, ch, frame, tmp_dir):
    """(albedo, normal, where from): the recording's layers, else `rfpt render --path-frame` at the
    frame's accumulated spp and the configs' seed, which draws the recorded pt_reset frame's own
    samples (the render's RGB is checked against the recording)."""
    if "albedo.R" in ch and "normal.X" in ch:
        return ch, "the recorded frames' layers"
    if args.oidn_guides == "none":
        return None, "none (--oidn-guides none): colour only"
    out = os.path.join(tmp_dir, f"guides_{frame:04d}.exr")
    cmd = [rfpt, "render", args.scene, "--camera-path", args.path, "--path-frame", str(frame), "--size", args.size,
           "--method", "pt", "--seed", str(args.seed), "--spp", str(samples_in_frame(args, frame)),
           "--aov", "albedo,normal", "--out", out, "--quiet"]
    p, _ = run(cmd)
    check_failure(p, f"OIDN guides of frame {frame}")
    guides = rc.read_exr(args.mods, out, "OIDN guides")
    np = args.mods["numpy"]
    diff = float(np.max(np.abs(rc.rgb_of(args.mods, guides, "", out) - rc.rgb_of(args.mods, ch, "", src))))
    args.guide_max_diff = max(getattr(args, "guide_max_diff", 0.0), diff)
    return guides, "rfpt render --path-frame K --aov albedo,normal at the frame's spp and seed"


def run_oidn(args, rfpt, pt_frames):
    """OIDN RT (hdr, quality high) on each pt_reset frame with albedo and normal guides."""
    oidn = args.mods["pyoidn"]
    rec = os.path.join(args.out, "frames", "oidn_reset")
    tmp_dir = os.path.join(args.out, "oidn_guides")
    os.makedirs(rec, exist_ok=True)
    os.makedirs(tmp_dir, exist_ok=True)
    dev = oidn.Device(oidn.OIDN_DEVICE_TYPE_CPU)
    dev.commit()
    out, sources, ms = [], set(), []
    try:
        for k, src in enumerate(pt_frames):
            ch = rc.read_exr(args.mods, src, "pt_reset frame")
            guides, source = oidn_guides(args, rfpt, src, ch, k, tmp_dir)
            sources.add(source)
            albedo = normal = None
            if guides is not None:
                albedo = rc.rgb_of(args.mods, guides, "albedo.", src)
                normal = rc.rgb_of(args.mods, guides, "normal.", src, ("X", "Y", "Z"))
            t0 = time.perf_counter()
            output = rc.oidn_filter(args.mods, dev, rc.rgb_of(args.mods, ch, "", src), albedo, normal)
            ms.append(1000 * (time.perf_counter() - t0))
            dst = os.path.join(rec, os.path.basename(src))
            rc.write_exr_rgb(args.mods, dst, output)
            out.append(dst)
    finally:
        dev.release()
    shutil.rmtree(tmp_dir)
    note = f"OIDN RT filter (pyoidn, hdr, quality high) on each pt_reset frame; albedo/normal guides: {'; '.join(sorted(sources))}"
    if hasattr(args, "guide_max_diff"):
        note += f" (largest |guide render RGB - recorded frame| {args.guide_max_diff:.3g}: 0 means the same samples)"
    log(args, note)
    return out, {"passes": {}, "oidn_cpu_ms": sum(ms) / len(ms), "note": note}


def diff_frames(args, rfpt, frames, refs):
    rows = []
    for k, (img, ref) in enumerate(zip(frames, refs)):
        m = rc.diff(rfpt, img, ref)
        rows.append({"frame": k, "relmse": m["relmse"], "flip": m["flip"], "nonfinite": m["nonfinite"]})
    return rows


def main():
    args = make_parser().parse_args()
    check_args(args)
    args.mods = rc.import_modules("oidn_reset" in args.config_list)
    rfpt = rc.find_rfpt(args)
    view_prefix(args)
    view_options = ["--record", "--camera-path"] + (["--temporal"] if any(CONFIGS[c] for c in args.config_list) else [])
    require_options(rfpt, "view", view_options)
    if args.reference_via == "render":
        require_options(rfpt, "render", ["--camera-path", "--path-frame"])
    os.makedirs(args.out, exist_ok=True)
    t0 = time.perf_counter()

    refs, ref_cache = references(args, rfpt)
    floor = reference_floor(args, refs)
    results = {}
    for name in args.config_list:
        if name == "oidn_reset":
            continue
        frames, summary = run_config(args, rfpt, name)
        results[name] = {"summary": summary, "rows": diff_frames(args, rfpt, frames, refs), "frames": frames}
        log(args, f"{name}: {summary['line']}")
    if "oidn_reset" in args.config_list:
        frames, summary = run_oidn(args, rfpt, results["pt_reset"]["frames"])
        results["oidn_reset"] = {"summary": summary, "rows": diff_frames(args, rfpt, frames, refs), "frames": frames}
    ordered = {c: results[c] for c in args.config_list}
    verdict = report.write_all(args, ordered, refs, floor, ref_cache, time.perf_counter() - t0)
    print(verdict)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except UsageError as e:
        print(f"temporal_bench: {e}", file=sys.stderr)
        sys.exit(2)
    except DeviceFailure as e:
        print(f"temporal_bench: {e}", file=sys.stderr)
        sys.exit(3)
