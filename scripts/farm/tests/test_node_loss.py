"""A node of a two-node cluster (ray.cluster_utils.Cluster, both on this machine) is lost mid-job:
its worker's frame is retried on the other node, and every frame still equals rfpt render's."""
import json
import logging
import os
import shutil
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

import ray  # noqa: E402
from ray.cluster_utils import Cluster  # noqa: E402

from rfpt_farm import cli  # noqa: E402

BINARY = os.environ.get("RFPT_BINARY", os.path.join(ROOT, "build", "rfpt"))
PATH = os.path.join(ROOT, "assets", "paths", "orbit.path")
# Frames long enough (tens of ms each on a quiet machine) that the lost node's worker is rendering
# one when its node goes: that frame is the one retried elsewhere.
OPTIONS = ["--size", "32x32", "--spp", "48", "--quiet"]
FRAMES = 12


class NodeLoss(unittest.TestCase):
    def test_lost_node_frames_are_retried_elsewhere(self):
        cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
        tmp = tempfile.mkdtemp(prefix="rfpt-farm-node-")
        try:
            node = cluster.add_node(num_cpus=1)
            cluster.wait_for_nodes()
            ray.init(address=cluster.address, log_to_driver=False, logging_level=logging.ERROR)
            out = os.path.join(tmp, "out")
            argv = ["builtin:cornell", "--out-dir", out, "--camera-path", PATH, "--frames", f"0-{FRAMES - 1}", "--workers", "2", "--binary", BINARY,
                    "--quiet", "--", *OPTIONS]
            result = {}
            runner = threading.Thread(target=lambda: result.update(rc=cli.main(argv, log=lambda m: result.setdefault("log", []).append(m))))
            runner.start()
            lost = None
            deadline = time.monotonic() + 120
            while runner.is_alive() and time.monotonic() < deadline:
                try:
                    with open(os.path.join(out, "manifest.json")) as f:
                        frames = json.load(f)["frames"]
                    on_node = [f for f in frames.values() if f.get("node") == node.node_id]
                    if sum(f["status"] == "done" for f in frames.values()) >= 2 and on_node:
                        lost = node.node_id
                        cluster.remove_node(node)
                        break
                except (OSError, ValueError, KeyError):
                    pass
                time.sleep(0.05)
            runner.join(300)
            self.assertIsNotNone(lost, "no frame rendered on the second node before the job ended")
            self.assertEqual(result.get("rc"), 0, result.get("log"))
            with open(os.path.join(out, "manifest.json")) as f:
                m = json.load(f)
            self.assertEqual(len(m["ray"]["nodes"]), 2)
            self.assertTrue(all(f["status"] == "done" for f in m["frames"].values()), m["frames"])
            self.assertGreaterEqual(sum(f["attempts"] for f in m["frames"].values()), FRAMES + 1, "no frame was retried after the node was lost")
            for k in range(FRAMES):
                ref = os.path.join(tmp, f"ref_{k}.exr")
                subprocess.run([BINARY, "render", "builtin:cornell", *OPTIONS, "--camera-path", PATH, "--path-frame", str(k), "--out", ref],
                               check=True, capture_output=True)
                with open(ref, "rb") as a, open(os.path.join(out, f"frame_{k:04d}.exr"), "rb") as b:
                    self.assertEqual(a.read(), b.read(), f"frame {k} differs from rfpt render's")
        finally:
            ray.shutdown()
            cluster.shutdown()
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
