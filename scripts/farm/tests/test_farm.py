"""The farm end to end on a local Ray cluster: frames equal `rfpt render --path-frame k` though a
render process is killed mid-job, reruns render only what is missing or changed, tiles assemble
into the untiled frame, bad input exits 2 with nothing written, and the manifest names Ray.

Run by CTest (tests/CMakeLists.txt) with .venv's python: python -m unittest discover scripts/farm/tests"""
import json
import logging
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

FARM_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROOT = os.path.dirname(os.path.dirname(FARM_DIR))
sys.path.insert(0, FARM_DIR)
os.environ["PYTHONPATH"] = FARM_DIR + (os.pathsep + os.environ["PYTHONPATH"] if os.environ.get("PYTHONPATH") else "")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import numpy as np  # noqa: E402
import OpenEXR  # noqa: E402
import ray  # noqa: E402

from rfpt_farm import cli  # noqa: E402

BINARY = os.environ.get("RFPT_BINARY", os.path.join(ROOT, "build", "rfpt"))
PATH = os.path.join(ROOT, "assets", "paths", "orbit.path")
OPTIONS = ["--size", "48x48", "--spp", "2", "--quiet"]


def farm(argv):
    messages = []
    rc = cli.main(argv + ["--binary", BINARY, "--quiet"] if "--" not in argv else
                  argv[:argv.index("--")] + ["--binary", BINARY, "--quiet"] + argv[argv.index("--"):], log=messages.append)
    return rc, messages


def render(k, out, extra=()):
    subprocess.run([BINARY, "render", "builtin:cornell", *OPTIONS, "--camera-path", PATH, "--path-frame", str(k), "--out", out, *extra],
                   check=True, capture_output=True)


def pixels(path):
    with OpenEXR.File(path, separate_channels=True) as f:
        return {k: v.pixels.copy() for k, v in f.channels().items()}


def read(path):
    with open(path, "rb") as f:
        return f.read()


def manifest(out_dir):
    with open(os.path.join(out_dir, "manifest.json")) as f:
        return json.load(f)


class Farm(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # One local cluster for every test here (a start costs seconds); the farm joins it.
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level=logging.ERROR, namespace="rfpt-farm-test")
        cls.tmp = tempfile.mkdtemp(prefix="rfpt-farm-test-")

    @classmethod
    def tearDownClass(cls):
        ray.shutdown()
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_killed_render_process_then_resume(self):
        out = os.path.join(self.tmp, "path")
        argv = ["builtin:cornell", "--out-dir", out, "--camera-path", PATH, "--frames", "0-11", "--workers", "2", "--", *OPTIONS]
        result = {}
        runner = threading.Thread(target=lambda: result.update(rc=farm(argv)))
        runner.start()
        # Once two frames are done, kill the render process of worker-0 while it renders the next.
        killed = None
        deadline = time.monotonic() + 120
        while runner.is_alive() and time.monotonic() < deadline:
            try:
                frames = manifest(out)["frames"]
                pid_file = os.path.join(out, ".farm", "worker-0.pid")
                if sum(f["status"] == "done" for f in frames.values()) >= 2 and os.path.exists(pid_file):
                    killed = int(read(pid_file))
                    os.kill(killed, signal.SIGKILL)
                    break
            except (OSError, ValueError, KeyError):
                pass
            time.sleep(0.05)
        runner.join(300)
        self.assertIsNotNone(killed, "the job ended before a render process could be killed")
        rc, messages = result["rc"]
        self.assertEqual(rc, 0, messages)
        m = manifest(out)
        self.assertEqual(sorted(int(k) for k in m["frames"]), list(range(12)))
        attempts = {int(k): f["attempts"] for k, f in m["frames"].items()}
        self.assertTrue(all(f["status"] == "done" for f in m["frames"].values()), m["frames"])
        self.assertGreaterEqual(sum(attempts.values()), 13, f"no frame was retried after the kill: {attempts}")
        self.assertNotEqual(int(read(os.path.join(out, ".farm", "worker-0.pid"))), killed, "worker-0 did not start a new render process")
        self.assertEqual(m["ray"]["version"], ray.__version__)
        self.assertGreaterEqual(len(m["ray"]["nodes"]), 1)
        self.assertEqual(m["ray"]["workers"], 2)
        ref = os.path.join(self.tmp, "ref")
        os.makedirs(ref, exist_ok=True)
        for k in range(12):
            frame = os.path.join(out, f"frame_{k:04d}.exr")
            render(k, os.path.join(ref, f"{k}.exr"))
            self.assertEqual(read(frame), read(os.path.join(ref, f"{k}.exr")), f"frame {k} differs from rfpt render --path-frame {k}")
            self.assertEqual(cli.sha256_file(frame), m["frames"][str(k)]["sha256"])
        self.assertEqual([n for n in os.listdir(out) if "tmp" in n], [], "a temporary file was left behind")

        # A rerun renders nothing.
        stamps = {k: os.stat(os.path.join(out, f"frame_{k:04d}.exr")).st_mtime_ns for k in range(12)}
        rc, messages = farm(argv)
        self.assertEqual(rc, 0, messages)
        self.assertIn("done already", messages[-1])
        self.assertEqual(stamps, {k: os.stat(os.path.join(out, f"frame_{k:04d}.exr")).st_mtime_ns for k in range(12)})

        # Deleted frames, and one whose file no longer matches its hash, render again, and only they.
        for k in (3, 7):
            os.unlink(os.path.join(out, f"frame_{k:04d}.exr"))
        with open(os.path.join(out, "frame_0005.exr"), "r+b") as f:
            f.seek(200)
            f.write(b"\0\1\2\3")
        rc, messages = farm(argv)
        self.assertEqual(rc, 0, messages)
        self.assertEqual(manifest(out)["last_run"]["frames_rendered"], 3)
        for k in range(12):
            frame = os.path.join(out, f"frame_{k:04d}.exr")
            if k in (3, 5, 7):
                self.assertEqual(read(frame), read(os.path.join(ref, f"{k}.exr")), k)
            else:
                self.assertEqual(os.stat(frame).st_mtime_ns, stamps[k], f"frame {k} was rendered again")

        # Another job into the same directory is refused, the manifest untouched.
        before = read(os.path.join(out, "manifest.json"))
        rc, messages = farm(["builtin:cornell", "--out-dir", out, "--camera-path", PATH, "--frames", "0-11", "--", "--size", "48x48", "--spp", "3"])
        self.assertEqual(rc, 2, messages)
        self.assertIn("another job", messages[-1])
        self.assertEqual(read(os.path.join(out, "manifest.json")), before)

    def test_tiles_assemble_into_the_untiled_frame(self):
        out = os.path.join(self.tmp, "tiles")
        rc, messages = farm(["builtin:cornell", "--out-dir", out, "--camera-path", PATH, "--frames", "9-10", "--tiles", "4", "--workers", "2",
                             "--png", "--", *OPTIONS, "--aov", "variance", "--exposure", "1.5"])
        self.assertEqual(rc, 0, messages)
        for k in (9, 10):
            ref = os.path.join(self.tmp, f"untiled_{k}.exr")
            ref_png = os.path.join(self.tmp, f"untiled_{k}.png")
            render(k, ref, ["--aov", "variance", "--exposure", "1.5", "--png", ref_png])
            self.assertEqual(read(os.path.join(out, f"frame_{k:04d}.png")), read(ref_png), f"frame {k}: the assembled PNG differs from the untiled one")
            got, want = pixels(os.path.join(out, f"frame_{k:04d}.exr")), pixels(ref)
            self.assertEqual(sorted(got), sorted(want))
            for name in want:
                self.assertEqual(got[name].dtype, want[name].dtype, name)
                self.assertTrue(np.array_equal(got[name], want[name]), f"frame {k}, channel {name}: tiles differ from the untiled frame")
        self.assertEqual(manifest(out)["job"]["tiles"], 4)

    def test_shutter_angle_frames_equal_rfpt_render_with_their_shutter(self):
        scene = os.path.join(ROOT, "assets", "motion_blur.gltf")
        out = os.path.join(self.tmp, "shutter")
        rc, messages = farm([scene, "--out-dir", out, "--frames", "1-2", "--fps", "4", "--shutter-angle", "180", "--workers", "2",
                             "--", "--size", "32x32", "--spp", "4", "--quiet"])
        self.assertEqual(rc, 0, messages)
        for k in (1, 2):
            ref = os.path.join(self.tmp, f"shutter_{k}.exr")
            t = k / 4.0
            subprocess.run([BINARY, "render", scene, "--size", "32x32", "--spp", "4", "--quiet", "--shutter", f"{t!r},{t + 0.5 / 4.0!r}",
                            "--out", ref], check=True, capture_output=True)
            self.assertEqual(read(os.path.join(out, f"frame_{k:04d}.exr")), read(ref), f"frame {k} differs from rfpt render --shutter")

    def test_a_frame_that_always_crashes_fails_alone_with_exit_1(self):
        # A binary whose render process dies whenever it is handed frame 2 (and only then).
        wrapper = os.path.join(self.tmp, "crashes_on_frame_2")
        with open(wrapper, "w") as f:
            f.write(f"""#!{sys.executable}
import subprocess, sys
real, args = {BINARY!r}, sys.argv[1:]
if args[:1] != ["batch"] or "--check" in args:
    sys.exit(subprocess.call([real] + args))
p = subprocess.Popen([real] + args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
print(p.stdout.readline(), end="", flush=True)
for line in sys.stdin:
    if "--path-frame 2 " in line:
        p.kill()
        sys.exit(1)
    p.stdin.write(line)
    p.stdin.flush()
    print(p.stdout.readline(), end="", flush=True)
""")
        os.chmod(wrapper, 0o755)
        out = os.path.join(self.tmp, "crash")
        messages = []
        rc = cli.main(["builtin:cornell", "--out-dir", out, "--camera-path", PATH, "--frames", "0-3", "--workers", "2", "--retries", "2",
                       "--binary", wrapper, "--quiet", "--", *OPTIONS], log=messages.append)
        self.assertEqual(rc, 1, messages)
        self.assertTrue(messages[-1].startswith("rfpt-farm: error: 1 frame(s) failed after 3 attempts: 2 "), messages)
        m = manifest(out)
        self.assertEqual(m["frames"]["2"]["status"], "failed")
        self.assertEqual(m["frames"]["2"]["attempts"], 3)
        self.assertFalse(os.path.exists(os.path.join(out, "frame_0002.exr")))
        for k in (0, 1, 3):
            self.assertEqual(m["frames"][str(k)]["status"], "done")
            self.assertTrue(os.path.isfile(os.path.join(out, f"frame_{k:04d}.exr")))

    def test_bad_input_exits_2_and_writes_nothing(self):
        script = os.path.join(ROOT, "scripts", "rfpt-farm")
        for name, argv, why in [
            ("missing_scene", [os.path.join(self.tmp, "no_such.gltf"), "--frames", "0-3"], "no such scene file"),
            ("bad_option", ["builtin:cornell", "--frames", "0-3", "--", "--method", "nope"], "--method must be"),
            ("bad_frames", ["builtin:cornell", "--frames", "5-2"], "--frames"),
            ("bad_path", ["builtin:cornell", "--camera-path", os.path.join(ROOT, "assets", "cornell.gltf"), "--frames", "0-1"], "cornell.gltf"),
        ]:
            out = os.path.join(self.tmp, "bad_" + name)
            p = subprocess.run([script, *argv[:1], "--out-dir", out, "--binary", BINARY, *argv[1:]], capture_output=True, text=True)
            self.assertEqual(p.returncode, 2, (name, p.stderr))
            lines = p.stderr.strip().splitlines()
            self.assertEqual(len(lines), 1, (name, p.stderr))
            self.assertTrue(lines[0].startswith("rfpt-farm: error: "), lines)
            self.assertIn(why, lines[0])
            self.assertFalse(os.path.exists(out), f"{name}: the farm created {out}")


if __name__ == "__main__":
    unittest.main()
