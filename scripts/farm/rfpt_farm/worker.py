"""The Ray actor of one worker slot: it keeps one `rfpt batch` process (the scene loaded and its
acceleration structures built once) and feeds it one job line per task. A process that dies is
started again by the next task; the task it was rendering fails and the driver retries it."""
import json
import os
import shlex
import signal
import subprocess
import tempfile
import time

import ray


class RenderProcessDied(Exception):
    pass


def _tail(path, n=400):
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - n))
            return f.read().decode(errors="replace").strip().splitlines()[-1:] or [""]
    except OSError:
        return [""]


class RenderWorker:
    def __init__(self, name, binary, scene, options, pid_dir=None):
        self.name = name
        self.command = [binary, "batch", scene, *options, "--quiet"]
        self.pid_dir = pid_dir
        self.tmp = tempfile.mkdtemp(prefix="rfpt-farm-")
        self.err_path = os.path.join(self.tmp, "rfpt.stderr")
        self.proc = None
        self.starts = 0
        ctx = ray.get_runtime_context()
        self.node_id = ctx.get_node_id()
        self.node_ip = ray.util.get_node_ip_address()

    def _start(self):
        err = open(self.err_path, "ab")
        self.proc = subprocess.Popen(self.command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=err, text=True, bufsize=1)
        err.close()
        self.starts += 1
        ready = self.proc.stdout.readline()
        if not ready:
            rc = self.proc.wait()
            raise RenderProcessDied(f"rfpt batch exited {rc} before it was ready: {_tail(self.err_path)[0]}")
        if self.pid_dir and os.path.isdir(self.pid_dir):
            try:
                with open(os.path.join(self.pid_dir, self.name + ".pid"), "w") as f:
                    f.write(f"{self.proc.pid}\n")
            except OSError:
                pass
        return json.loads(ready)

    def info(self):
        return {"worker": self.name, "node": self.node_id, "ip": self.node_ip, "pid": self.proc.pid if self.proc else None,
                "starts": self.starts}

    def render(self, key, options, png):
        """Renders one job line; returns the files' bytes, or {"ok": False, ...}. Never raises for a
        render that failed: the driver decides whether to retry."""
        t0 = time.perf_counter()
        base = {"worker": self.name, "node": self.node_id, "ip": self.node_ip}
        try:
            if self.proc is None or self.proc.poll() is not None:
                self._start()
        except (RenderProcessDied, OSError, ValueError) as e:
            return {**base, "ok": False, "error": str(e), "seconds_in_actor": time.perf_counter() - t0}
        exr = os.path.join(self.tmp, key + ".exr")
        png_path = os.path.join(self.tmp, key + ".png") if png else None
        words = list(options) + ["--out", exr] + (["--png", png_path] if png else [])
        pid = self.proc.pid
        try:
            self.proc.stdin.write(shlex.join(words) + "\n")
            self.proc.stdin.flush()
            answer = self.proc.stdout.readline()
        except (BrokenPipeError, OSError):
            answer = ""
        if not answer:
            rc = self.proc.wait()
            why = f"signal {signal.Signals(-rc).name}" if rc < 0 else f"exit {rc}"
            self.proc = None
            return {**base, "ok": False, "pid": pid, "error": f"the render process {pid} died ({why}): {_tail(self.err_path)[0]}",
                    "seconds_in_actor": time.perf_counter() - t0}
        r = json.loads(answer)
        if not r.get("ok"):
            if r.get("exit") == 3:
                self.proc.wait()
                self.proc = None
            return {**base, "ok": False, "pid": pid, "error": r.get("error", "?"), "seconds_in_actor": time.perf_counter() - t0}
        out = {**base, "ok": True, "pid": pid, "seconds": r["seconds"], "spp": r["spp"]}
        with open(exr, "rb") as f:
            out["exr"] = f.read()
        os.unlink(exr)
        if png:
            with open(png_path, "rb") as f:
                out["png"] = f.read()
            os.unlink(png_path)
        out["seconds_in_actor"] = time.perf_counter() - t0
        return out

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        return True
