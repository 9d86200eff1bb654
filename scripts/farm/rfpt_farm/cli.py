"""scripts/rfpt-farm: the driver. Checks the job on this machine, starts (or joins) a Ray cluster,
keeps one RenderWorker actor per worker slot, hands out frames (or tiles) as workers free up,
retries failures on any worker, and writes the frames and manifest.json atomically as they finish.

Exit codes: 0 every frame done; 1 frames failed after their retries (named on stderr); 2 bad input,
found before any worker starts, with nothing written; 3 Ray could not start or join the cluster."""
import argparse
import collections
import os
import shlex
import subprocess
import sys
import tempfile
import time

from rfpt_farm.files import sha256_bytes, sha256_file, write_atomically, write_json_atomically

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
MANIFEST = "manifest.json"
# Options of RENDER_OPTIONS that the farm sets per frame itself.
FARM_OWNED = {"out", "png", "stats", "path-frame", "camera-path", "region", "time"}


class InputProblem(Exception):
    """Bad input: one line, exit 2, nothing written."""


class ClusterProblem(Exception):
    """The cluster could not be started or joined: one line, exit 3."""


def usage_parser():
    p = argparse.ArgumentParser(
        prog="rfpt-farm",
        usage="rfpt-farm SCENE --out-dir DIR (--frames A-B [--fps F] [--shutter-angle DEG] | --camera-path FILE --frames A-B)\n"
        "                 [--tiles N] [--workers N] [--address auto|HOST:PORT] [--retries N] [--png] [--quiet] [--force]\n"
        "                 [--binary RFPT] -- RENDER_OPTIONS...",
        description="Renders the frames of an animation or a camera path on a Ray cluster (a local one by default): "
        "frame k of a camera path is `rfpt render SCENE RENDER_OPTIONS --camera-path FILE --path-frame k`, "
        "frame k of an animation `rfpt render SCENE RENDER_OPTIONS --time k/F`, bit for bit.",
        epilog="exit codes: 0 every frame done, 1 frames failed after their retries, 2 bad input (nothing written), "
        "3 Ray could not start or join the cluster")
    p.add_argument("scene", metavar="SCENE", help="a .gltf/.glb path or builtin:NAME")
    p.add_argument("--out-dir", required=True, metavar="DIR", help="DIR/frame_%%04d.exr (.png), DIR/manifest.json")
    p.add_argument("--frames", required=True, metavar="A-B", help="the frames to render, A to B inclusive (or one frame K)")
    p.add_argument("--fps", type=float, default=None, metavar="F", help="an animation's frame rate: frame k at time k/F (default 24)")
    p.add_argument("--shutter-angle", type=float, default=None, metavar="DEG", help="the shutter [k/F, k/F + DEG/360/F]")
    p.add_argument("--camera-path", metavar="FILE", help="frame k from the camera of frame k of this `rfpt view --camera-path` file")
    p.add_argument("--tiles", type=int, default=1, metavar="N", help="render each frame as N windows, separate tasks, assembled")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="render processes (default: one per GPU of the cluster, else one per node)")
    p.add_argument("--address", default=None, metavar="auto|HOST:PORT", help="join this Ray cluster (default: start a local one)")
    p.add_argument("--retries", type=int, default=3, metavar="N", help="retries of a failed frame or tile, on any worker (default 3)")
    p.add_argument("--png", action="store_true", help="also DIR/frame_%%04d.png")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--force", action="store_true", help="render a different job into a DIR that holds another")
    p.add_argument("--binary", default=None, metavar="RFPT",
                   help="the rfpt binary, at this path on every node (default: $RFPT_BINARY, else build/rfpt of this checkout)")
    return p


def parse_frames(text):
    try:
        if "-" in text:
            a, b = text.split("-", 1)
            a, b = int(a), int(b)
        else:
            a = b = int(text)
    except ValueError:
        raise InputProblem(f"--frames must be A-B or K (whole numbers >= 0), got '{text}'")
    if a < 0 or b < a:
        raise InputProblem(f"--frames {text}: needs 0 <= A <= B")
    return list(range(a, b + 1))


def option_names(words):
    for w in words:
        if w.startswith("--"):
            yield w[2:].split("=", 1)[0]


def option_value(words, name, default=None):
    value = default
    for i, w in enumerate(words):
        if w == "--" + name and i + 1 < len(words):
            value = words[i + 1]
        elif w.startswith("--" + name + "="):
            value = w.split("=", 1)[1]
    return value


def frame_size(render_options):
    size = option_value(render_options, "size", "512x512")
    try:
        w, h = size.split("x")
        return int(w), int(h)
    except ValueError:
        raise InputProblem(f"--size must be WxH, got '{size}'")


class Job:
    """What was asked: the identity a manifest records, and the tasks (frame, tile) it makes."""

    def __init__(self, args, render_options, binary):
        self.args = args
        self.binary = binary
        self.scene = args.scene if args.scene.startswith("builtin:") else os.path.abspath(args.scene)
        self.render_options = list(render_options)
        if not self.scene.startswith("builtin:") and not os.path.isfile(self.scene):
            raise InputProblem(f"{args.scene}: no such scene file")
        if args.camera_path and not os.path.isfile(args.camera_path):
            raise InputProblem(f"{args.camera_path}: no such camera path file")
        self.frames = parse_frames(args.frames)
        self.camera_path = os.path.abspath(args.camera_path) if args.camera_path else None
        self.animated = self.camera_path is None or args.fps is not None
        self.fps = args.fps if args.fps is not None else 24.0
        if not self.fps > 0:
            raise InputProblem(f"--fps must be positive, got {args.fps}")
        if args.shutter_angle is not None:
            if self.camera_path is not None and args.fps is None:
                raise InputProblem("--shutter-angle is an animation's: give --fps F with it")
            if "--shutter" not in rfpt_help(binary):
                raise InputProblem(f"--shutter-angle needs `rfpt render --shutter`, which {binary} does not have")
            if not 0 < args.shutter_angle <= 360:
                raise InputProblem(f"--shutter-angle must be in (0, 360], got {args.shutter_angle}")
        if args.tiles < 1:
            raise InputProblem(f"--tiles must be at least 1, got {args.tiles}")
        if args.retries < 0:
            raise InputProblem(f"--retries must be >= 0, got {args.retries}")
        if args.workers is not None and args.workers < 1:
            raise InputProblem(f"--workers must be at least 1, got {args.workers}")
        for name in option_names(self.render_options):
            if name in FARM_OWNED:
                raise InputProblem(f"--{name} is the farm's to set per frame; leave it out of RENDER_OPTIONS")
        self.width, self.height = frame_size(self.render_options)
        self.regions = None
        if args.tiles > 1:
            from rfpt_farm.tiles import tile_regions
            try:
                self.regions = tile_regions(self.width, self.height, args.tiles)
            except ValueError as e:
                raise InputProblem(str(e))

    def batch_options(self):
        """The options of every worker's `rfpt batch` process."""
        return self.render_options + (["--camera-path", self.camera_path] if self.camera_path else [])

    def frame_options(self, k):
        """One frame's options on a job line: the one place where what varies per frame is spelt."""
        words = []
        if self.camera_path:
            words += ["--path-frame", str(k)]
        if self.animated:
            t = k / self.fps
            # A shutter gives the frame its times; rfpt takes --time or --shutter, not both.
            if self.args.shutter_angle is not None:
                words += ["--shutter", f"{t!r},{t + self.args.shutter_angle / 360.0 / self.fps!r}"]
            else:
                words += ["--time", repr(t)]
        return words

    def tasks(self, frames):
        out = []
        for k in frames:
            if self.regions is None:
                out.append(Task(k, None, self.frame_options(k)))
            else:
                for i, (x, y, w, h) in enumerate(self.regions):
                    out.append(Task(k, i, self.frame_options(k) + ["--region", f"{x},{y},{w},{h}"]))
        return out

    def identity(self):
        scene_hash = None if self.scene.startswith("builtin:") else sha256_file(self.scene)
        return {
            "scene": self.scene,
            "scene_sha256": scene_hash,
            "render_options": self.render_options,
            "camera_path": self.camera_path,
            "camera_path_sha256": sha256_file(self.camera_path) if self.camera_path else None,
            "fps": self.fps if self.animated else None,
            "shutter_angle": self.args.shutter_angle,
            "tiles": self.args.tiles,
            "png": self.args.png,
        }


class Task:
    def __init__(self, frame, tile, options):
        self.frame, self.tile, self.options = frame, tile, options
        self.attempts = 0
        self.errors = []

    @property
    def key(self):
        return f"frame_{self.frame:04d}" + ("" if self.tile is None else f"_tile{self.tile}")


def rfpt_help(binary):
    try:
        return subprocess.run([binary, "render", "--help"], capture_output=True, text=True, timeout=60).stdout
    except OSError:
        return ""


def find_binary(args):
    b = args.binary or os.environ.get("RFPT_BINARY") or os.path.join(ROOT, "build", "rfpt")
    if not (os.path.isfile(b) and os.access(b, os.X_OK)):
        raise InputProblem(f"{b}: no rfpt binary there (build it: scripts/setup.sh, or give --binary)")
    return os.path.abspath(b)


def check_on_driver(job, frames):
    """Every task's job line through `rfpt batch --check` here, before any worker starts: the scene
    loads, the options parse, each frame's pose, camera and memory plan are valid."""
    with tempfile.TemporaryDirectory(prefix="rfpt-farm-check-") as tmp:
        lines = []
        for t in job.tasks(frames):
            words = t.options + ["--out", os.path.join(tmp, t.key + ".exr")]
            if job.args.png:
                words += ["--png", os.path.join(tmp, t.key + ".png")]
            lines.append(shlex.join(words))
        cmd = [job.binary, "batch", job.scene, *job.batch_options(), "--check", "--quiet"]
        p = subprocess.run(cmd, input="\n".join(lines) + "\n", capture_output=True, text=True)
    answers = [l for l in p.stdout.splitlines() if l.startswith("{")]
    if p.returncode != 0 or not answers:
        err = [l for l in p.stderr.splitlines() if l.strip()]
        msg = err[-1] if err else f"rfpt batch --check exited {p.returncode}"
        raise InputProblem(msg[len("rfpt: error: "):] if msg.startswith("rfpt: error: ") else msg)
    import json
    tasks = job.tasks(frames)
    for t, a in zip(tasks, (json.loads(l) for l in answers[1:])):
        if not a.get("ok"):
            raise InputProblem(f"frame {t.frame}: {a.get('error')}")
    if len(answers) - 1 != len(tasks):
        raise InputProblem(f"rfpt batch --check answered {len(answers) - 1} of {len(tasks)} job lines")


def tone_map(job, exr_bytes):
    """The PNG `rfpt render --png` writes for the image of these EXR bytes (`rfpt png`, the same
    tone mapping), for a frame assembled from tiles."""
    with tempfile.TemporaryDirectory(prefix="rfpt-farm-png-") as tmp:
        exr, png = os.path.join(tmp, "frame.exr"), os.path.join(tmp, "frame.png")
        with open(exr, "wb") as f:
            f.write(exr_bytes)
        exposure = option_value(job.render_options, "exposure", "1")
        r = subprocess.run([job.binary, "png", exr, "--out", png, "--exposure", exposure], capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"rfpt png: {r.stderr.strip()}")
        with open(png, "rb") as f:
            return f.read()


def frame_files(out_dir, k, png):
    exr = os.path.join(out_dir, f"frame_{k:04d}.exr")
    return exr, (os.path.join(out_dir, f"frame_{k:04d}.png") if png else None)


def load_manifest(path):
    import json
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as e:
        raise InputProblem(f"{path}: not a readable manifest ({e}); use --force to start anew")


def frames_to_render(job, manifest, out_dir):
    """The frames missing, not done, or whose files do not match the manifest's hashes."""
    todo = []
    entries = (manifest or {}).get("frames", {})
    for k in job.frames:
        e = entries.get(str(k))
        exr, png = frame_files(out_dir, k, job.args.png)
        ok = e is not None and e.get("status") == "done" and os.path.isfile(exr) and sha256_file(exr) == e.get("sha256")
        if ok and png:
            ok = os.path.isfile(png) and sha256_file(png) == e.get("png_sha256")
        if not ok:
            todo.append(k)
    return todo


class ProgressBar:
    def __init__(self, total, quiet):
        self.total, self.quiet = total, quiet
        self.tty = sys.stderr.isatty()
        self.t0 = time.monotonic()
        self.last = 0.0
        self.last_done = -1

    def update(self, done, failed, running, force=False):
        if self.quiet:
            return
        now = time.monotonic()
        if not force and now - self.last < 0.5 and done == self.last_done:
            return
        self.last = now
        el = now - self.t0
        rate = done / el if el > 0 else 0.0
        eta = (self.total - done - failed) / rate if rate > 0 else float("nan")
        text = (f"{done}/{self.total} frames done, {failed} failed, {running} running, "
                f"{rate:.2f} frames/s, ETA {eta:.0f} s" if eta == eta else
                f"{done}/{self.total} frames done, {failed} failed, {running} running, ETA ?")
        if self.tty:
            n = 30 * (done + failed) // max(1, self.total)
            sys.stderr.write(f"\r[{'=' * n}{' ' * (30 - n)}] {text}\x1b[K")
            sys.stderr.flush()
        elif done != self.last_done:
            sys.stderr.write(f"rfpt-farm: {text}\n")
        self.last_done = done

    def close(self):
        if not self.quiet and self.tty:
            sys.stderr.write("\n")


def start_ray(address):
    """A local cluster, or the one at `address`; Ray's own output stays in its log files."""
    import logging
    import ray
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if ray.is_initialized():
        return ray, False
    kwargs = dict(log_to_driver=False, logging_level=logging.ERROR, configure_logging=True, namespace="rfpt-farm")
    farm_dir = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if address:
        # The nodes import the farm from the package shipped with the job.
        kwargs["runtime_env"] = {"py_modules": [os.path.join(farm_dir, "rfpt_farm")]}
        ray.init(address=address, **kwargs)
    else:
        os.environ["PYTHONPATH"] = farm_dir + (os.pathsep + os.environ["PYTHONPATH"] if os.environ.get("PYTHONPATH") else "")
        ray.init(include_dashboard=False, **kwargs)
    return ray, True


def cluster_description(ray):
    nodes = [{"node": n["NodeID"], "ip": n["NodeManagerAddress"], "resources": n.get("Resources", {})} for n in ray.nodes() if n.get("Alive")]
    ctx = ray.get_runtime_context()
    return {"version": ray.__version__, "address": ctx.gcs_address, "nodes": nodes, "resources": ray.cluster_resources()}


def run(args, render_options, log):
    binary = find_binary(args)
    job = Job(args, render_options, binary)
    out_dir = os.path.abspath(args.out_dir)
    manifest_path = os.path.join(out_dir, MANIFEST)
    identity = job.identity()
    old = load_manifest(manifest_path) if os.path.isdir(out_dir) else None
    if old is not None and old.get("job") != identity and not args.force:
        raise InputProblem(f"{manifest_path}: the directory holds another job (its manifest's); use --force to replace it")
    if old is not None and old.get("job") != identity:
        old = None
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise InputProblem(f"{out_dir}: --out-dir is not a directory")
    todo = frames_to_render(job, old, out_dir)
    check_on_driver(job, todo or job.frames[:1])
    os.makedirs(out_dir, exist_ok=True)
    if not os.access(out_dir, os.W_OK):
        raise InputProblem(f"{out_dir}: --out-dir is not writable")

    manifest = old or {"job": identity, "frames": {}}
    manifest["job"] = identity
    manifest["rfpt"] = {"binary": binary, "batch_options": job.batch_options()}
    for k in job.frames:
        manifest["frames"].setdefault(str(k), {"status": "pending", "attempts": 0})
    if not todo:
        log(f"rfpt-farm: all {len(job.frames)} frames are done already ({manifest_path})")
        return 0

    try:
        ray, started = start_ray(args.address)
    except Exception as e:  # Ray's own errors: no cluster at that address, no room for its object store, ...
        raise ClusterProblem(f"Ray did not start{' at ' + args.address if args.address else ''}: {str(e).splitlines()[0] if str(e) else type(e).__name__}")
    try:
        return render_frames(ray, job, todo, out_dir, manifest, manifest_path, log)
    finally:
        if started:
            ray.shutdown()


def render_frames(ray, job, todo, out_dir, manifest, manifest_path, log):
    from ray.exceptions import RayActorError, RayError
    from rfpt_farm.worker import RenderWorker

    args = job.args
    manifest["ray"] = cluster_description(ray)
    resources = ray.cluster_resources()
    gpus = int(resources.get("GPU", 0))
    n_workers = args.workers or (gpus if gpus > 0 else len(manifest["ray"]["nodes"]))
    cpus = float(resources.get("CPU", 1))
    per_cpu = min(1.0, cpus / n_workers)
    pid_dir = os.path.join(out_dir, ".farm")
    os.makedirs(pid_dir, exist_ok=True)
    # An actor that dies (its process, its node) is restarted by Ray wherever there is room.
    Actor = ray.remote(RenderWorker).options(num_cpus=per_cpu, num_gpus=1 if gpus >= n_workers and gpus > 0 else 0,
                                            max_restarts=-1, max_task_retries=0, scheduling_strategy="SPREAD")
    t_actors = time.monotonic()
    actors = [Actor.remote(f"worker-{i}", job.binary, job.scene, job.batch_options(), pid_dir) for i in range(n_workers)]
    # Their Python processes start before the first frame is timed (seconds on a busy machine, once
    # per run); each one's rfpt batch process starts with its first frame, inside the timing.
    ray.get([a.info.remote() for a in actors])
    actors_ready = time.monotonic() - t_actors
    manifest["ray"]["workers"] = n_workers
    write_json_atomically(manifest_path, manifest)

    tasks = job.tasks(todo)
    pending = collections.deque(tasks)
    tiles_done = collections.defaultdict(dict)  # frame -> tile -> (region, bytes)
    per_frame = collections.defaultdict(lambda: {"attempts": 0, "seconds": 0.0, "workers": set(), "nodes": set()})
    idle = list(range(n_workers))
    running = {}
    recovering = {}  # a ping of an actor being restarted -> the actor
    done, failed = set(), {}
    overheads = []
    bar = ProgressBar(len(todo), args.quiet)
    t_start = time.monotonic()

    def finish_frame(k, exr_bytes, png_bytes, spp):
        exr, png = frame_files(out_dir, k, args.png)
        write_atomically(exr, exr_bytes)
        if png_bytes is not None:
            write_atomically(png, png_bytes)
        f = per_frame[k]
        manifest["frames"][str(k)] = {
            "status": "done", "attempts": f["attempts"], "node": sorted(f["nodes"])[0] if len(f["nodes"]) == 1 else sorted(f["nodes"]),
            "worker": sorted(f["workers"])[0] if len(f["workers"]) == 1 else sorted(f["workers"]), "seconds": round(f["seconds"], 6),
            "spp": spp, "sha256": sha256_bytes(exr_bytes), "png_sha256": sha256_bytes(png_bytes) if png_bytes is not None else None,
            "file": os.path.basename(exr)}
        write_json_atomically(manifest_path, manifest)
        done.add(k)

    while pending or running:
        while idle and pending:
            a = idle.pop(0)
            t = pending.popleft()
            t.attempts += 1
            per_frame[t.frame]["attempts"] += 1
            ref = actors[a].render.remote(t.key, t.options, args.png)
            running[ref] = (a, t, time.perf_counter())
        ready, _ = ray.wait(list(running) + list(recovering), num_returns=1, timeout=0.25)
        for ref in ready:
            if ref in recovering:
                a = recovering.pop(ref)
                try:
                    ray.get(ref)
                    idle.append(a)
                except RayError:
                    recovering[actors[a].info.remote()] = a
                continue
            a, t, t_sent = running.pop(ref)
            try:
                r = ray.get(ref)
                idle.append(a)
            except RayActorError as e:
                # Lost with its node or its process: Ray restarts it where there is room; it gets
                # work again once it answers, and its frame goes to whichever worker is free.
                r = {"ok": False, "error": f"worker-{a} was lost ({type(e).__name__}); Ray restarts it"}
                recovering[actors[a].info.remote()] = a
            except RayError as e:
                idle.append(a)
                r = {"ok": False, "error": f"worker-{a}: {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"}
            if r.get("ok"):
                overheads.append(time.perf_counter() - t_sent - r["seconds_in_actor"])
                f = per_frame[t.frame]
                f["seconds"] += r["seconds"]
                f["workers"].add(r["worker"])
                f["nodes"].add(r["node"])
                if t.tile is None:
                    finish_frame(t.frame, r["exr"], r.get("png"), r["spp"])
                else:
                    tiles_done[t.frame][t.tile] = (job.regions[t.tile], r["exr"], r["spp"])
                    if len(tiles_done[t.frame]) == len(job.regions):
                        from rfpt_farm.tiles import assemble
                        parts = tiles_done.pop(t.frame)
                        data = assemble([(parts[i][0], parts[i][1]) for i in range(len(job.regions))], job.width, job.height)
                        finish_frame(t.frame, data, tone_map(job, data) if args.png else None, parts[0][2])
            else:
                t.errors.append(r.get("error", "?"))
                if t.attempts <= args.retries:
                    pending.append(t)
                elif t.frame not in failed:
                    failed[t.frame] = t.errors[-1]
                    pending = collections.deque(p for p in pending if p.frame != t.frame)
                    tiles_done.pop(t.frame, None)
                    manifest["frames"][str(t.frame)] = {"status": "failed", "attempts": per_frame[t.frame]["attempts"], "errors": t.errors}
                    write_json_atomically(manifest_path, manifest)
        bar.update(len(done), len(failed), len(running))
    bar.update(len(done), len(failed), 0, force=True)
    bar.close()
    elapsed = time.monotonic() - t_start
    for actor in actors:
        try:
            ray.get(actor.stop.remote(), timeout=15)
        except Exception:
            pass
        ray.kill(actor, no_restart=True)
    manifest["last_run"] = {"frames_rendered": len(done), "seconds": round(elapsed, 3), "workers": n_workers,
                            "actors_start_seconds": round(actors_ready, 3),
                            "ray_overhead_ms_per_task": round(1000 * sum(overheads) / len(overheads), 3) if overheads else None}
    write_json_atomically(manifest_path, manifest)
    if failed:
        names = ", ".join(str(k) for k in sorted(failed))
        first = sorted(failed)[0]
        log(f"rfpt-farm: error: {len(failed)} frame(s) failed after {args.retries + 1} attempts: {names} (frame {first}: {failed[first]})")
        return 1
    log(f"rfpt-farm: {len(done)} frames in {elapsed:.1f} s ({len(done) / elapsed:.2f} frames/s) on {n_workers} workers; {manifest_path}")
    return 0


def main(argv, log=None):
    if log is None:
        def log(msg):
            print(msg, file=sys.stderr)
    if "--" in argv:
        i = argv.index("--")
        own, render_options = argv[:i], argv[i + 1:]
    else:
        own, render_options = argv, []
    parser = usage_parser()
    try:
        args = parser.parse_args(own)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    try:
        return run(args, render_options, log)
    except InputProblem as e:
        log(f"rfpt-farm: error: {e}")
        return 2
    except ClusterProblem as e:
        log(f"rfpt-farm: error: {e}")
        return 3
    except KeyboardInterrupt:
        log("rfpt-farm: interrupted; rerun the same command to resume")
        return 130
