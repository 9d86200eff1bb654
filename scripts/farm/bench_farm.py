"""Frames per second of a camera-path job four ways: a shell loop of `rfpt render --path-frame k`
(start-up paid per frame), one `rfpt batch` process fed every frame (no Ray), and the farm with one
and with two workers; and Ray's overhead per frame (the farm's time per frame less the batch's, and
the round trip of a task less the time inside the actor). A benchmark, not a test: it prints numbers.

  .venv/bin/python scripts/farm/bench_farm.py [--frames 24] [--size 96x96] [--spp 4] [--reps 2]"""
import argparse
import json
import logging
import os
import shlex
import subprocess
import sys
import tempfile
import time

FARM_DIR = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(FARM_DIR))
sys.path.insert(0, FARM_DIR)
os.environ["PYTHONPATH"] = FARM_DIR + (os.pathsep + os.environ["PYTHONPATH"] if os.environ.get("PYTHONPATH") else "")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=24)
    p.add_argument("--size", default="96x96")
    p.add_argument("--spp", default="4")
    p.add_argument("--scene", default="builtin:cornell")
    p.add_argument("--camera-path", default=os.path.join(ROOT, "assets", "paths", "orbit.path"))
    p.add_argument("--reps", type=int, default=2, help="interleaved repetitions of each, the fastest kept (default 2)")
    p.add_argument("--binary", default=os.environ.get("RFPT_BINARY", os.path.join(ROOT, "build", "rfpt")))
    a = p.parse_args()
    options = ["--size", a.size, "--spp", a.spp, "--quiet"]
    n = a.frames
    tmp = tempfile.mkdtemp(prefix="rfpt-farm-bench-")
    print(f"bench_farm: {n} frames of {a.scene} at {a.size}, {a.spp} spp, path tracing, camera path {os.path.basename(a.camera_path)}")

    def loop_run(rep):
        t0 = time.perf_counter()
        for k in range(n):
            subprocess.run([a.binary, "render", a.scene, *options, "--camera-path", a.camera_path, "--path-frame", str(k),
                            "--out", os.path.join(tmp, f"loop_{k}.exr")], check=True)
        return time.perf_counter() - t0, None

    def batch_run(rep):
        lines = "".join(shlex.join(["--path-frame", str(k), "--out", os.path.join(tmp, f"batch_{k}.exr")]) + "\n" for k in range(n))
        t0 = time.perf_counter()
        out = subprocess.run([a.binary, "batch", a.scene, *options, "--camera-path", a.camera_path], input=lines, capture_output=True,
                             text=True, check=True).stdout
        return time.perf_counter() - t0, [json.loads(l)["seconds"] for l in out.splitlines()[1:]]

    import ray
    t0 = time.perf_counter()
    ray.init(include_dashboard=False, log_to_driver=False, logging_level=logging.ERROR)
    startup = time.perf_counter() - t0
    from rfpt_farm import cli

    def farm_run(workers):
        def run(rep):
            d = os.path.join(tmp, f"farm{workers}_{rep}")
            rc = cli.main([a.scene, "--out-dir", d, "--camera-path", a.camera_path, "--frames", f"0-{n - 1}", "--workers", str(workers),
                           "--binary", a.binary, "--quiet", "--", *options], log=lambda m: None)
            if rc != 0:
                sys.exit(f"bench_farm: the farm exited {rc}")
            with open(os.path.join(d, "manifest.json")) as f:
                m = json.load(f)
            for k in range(n):
                with open(os.path.join(d, f"frame_{k:04d}.exr"), "rb") as f1, open(os.path.join(tmp, f"loop_{k}.exr"), "rb") as f2:
                    if f1.read() != f2.read():
                        sys.exit(f"bench_farm: the farm's frame {k} differs from rfpt render's")
            return m["last_run"]["seconds"], m["last_run"]["ray_overhead_ms_per_task"]
        return run

    # Interleaved repetitions, the fastest of each kept: a shared machine's load comes and goes.
    kinds = {"loop": loop_run, "batch": batch_run, "farm1": farm_run(1), "farm2": farm_run(2)}
    best = {}
    for rep in range(a.reps):
        for name, fn in kinds.items():
            secs, extra = fn(rep)
            if name not in best or secs < best[name][0]:
                best[name] = (secs, extra)
    loop, batch = best["loop"][0], best["batch"][0]
    per_frame = best["batch"][1]
    print(f"  (fastest of {a.reps} interleaved runs each; load average {os.getloadavg()[0]:.1f} at the end)")
    print(f"  shell loop of rfpt render:   {loop:7.2f} s  {n / loop:6.2f} frames/s")
    print(f"  one rfpt batch process:      {batch:7.2f} s  {n / batch:6.2f} frames/s  ({loop / batch:.2f}x the loop; "
          f"frames after the first {sum(per_frame[1:]) / (n - 1) * 1000:.0f} ms each)")
    for workers in (1, 2):
        s, overhead = best[f"farm{workers}"]
        line = f"  farm, {workers} worker{'s' if workers > 1 else ' '}:             {s:7.2f} s  {n / s:6.2f} frames/s  ({loop / s:.2f}x the loop"
        if workers == 1:
            line += f"; {(s - batch) / n * 1000:+.0f} ms/frame against the batch process; task round trip less actor time {overhead:.1f} ms"
        print(line + ")")
    print(f"  Ray local cluster start:     {startup:7.2f} s  (once per farm run; not in the farm rows)")
    ray.shutdown()
    print(f"  every farm frame equals rfpt render's; files in {tmp}")


if __name__ == "__main__":
    main()
