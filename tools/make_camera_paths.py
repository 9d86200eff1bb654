#!/usr/bin/env python3
"""Writes the Cornell-box camera paths of assets/paths/ (the temporal benchmark's).

    python3 tools/make_camera_paths.py [--out-dir assets/paths]

The viewer interpolates keyframes linearly (engine/camera/camera_path.h), so the orbit gets a key
every 4 frames: the chord between keys 4.2 degrees apart stays within 0.07 % of the radius.
Every path holds its last pose for its final frames so that convergence after the stop shows.
Deterministic: the same files on every run.
"""
import argparse
import math
import os

REPO = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
# assets/cornell.gltf: the camera at (0, 0, 3.9) looks along -z at the box [-1, 1]^3, open at z = +1.
HOME_DISTANCE = 3.9


def fmt(v):
    return " ".join(f"{x:.4f}" for x in v)


def key(frame, pos, target):
    return f"{frame} {fmt(pos)} {fmt(target)}"


def orbit():
    # About the box centre, -25 to +25 degrees. Past about 15 degrees the camera is beside a side
    # wall's plane and sees a strip of its unlit outside; the interior stays in view throughout.
    first, last_move, frames, step, half_arc = 0, 48, 64, 4, 25.0
    lines = ["# 64-frame orbit about the Cornell box centre, -25 to +25 degrees about the front view",
             f"# at the scene camera's distance {HOME_DISTANCE}; frames {last_move}..{frames - 1} hold the last pose."]
    for f in range(first, last_move + 1, step):
        a = math.radians(-half_arc + 2 * half_arc * (f - first) / (last_move - first))
        lines.append(key(f, (HOME_DISTANCE * math.sin(a), 0.0, HOME_DISTANCE * math.cos(a)), (0.0, 0.0, 0.0)))
    return lines


def pan_reveal():
    # Closer than the scene camera for more parallax: moving right, the strip of back wall that the
    # large box (x = -0.33, z = -0.28) hides slides left and the wall behind its right edge appears.
    z, x0, x1, last_move = 3.0, -0.8, 0.8, 40
    lines = ["# sideways pan at z = 3.0, looking along -z, x from -0.8 to +0.8: reveals back wall and",
             f"# red-wall area hidden behind the large box; frames {last_move}..63 hold the last pose."]
    for f in range(0, last_move + 1, 8):
        x = x0 + (x1 - x0) * f / last_move
        lines.append(key(f, (x, 0.0, z), (x, 0.0, z - 4.0)))
    return lines


def flythrough():
    # Fast: 4 units in 12 frames, with a small sideways drift so that it is not a pure zoom.
    keys = [(0, (0.0, 0.0, 3.9)), (6, (0.15, 0.05, 1.9)), (12, (0.25, 0.1, 0.3)),
            (16, (0.2, 0.08, 0.1)), (22, (0.05, 0.02, 1.8)), (28, (0.0, 0.0, 3.9))]
    lines = ["# fast fly-in toward the back wall (to 1.1 from it, frame 16) and back out to the scene",
             "# camera's pose (frame 28), always looking along -z; frames 28..63 hold it."]
    for f, p in keys:
        lines.append(key(f, p, (p[0], p[1], p[2] - 4.0)))
    return lines


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out-dir", default=os.path.join(REPO, "assets", "paths"))
    args = p.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    for name, make in (("orbit", orbit), ("pan_reveal", pan_reveal), ("flythrough", flythrough)):
        path = os.path.join(args.out_dir, f"{name}.path")
        with open(path, "w") as f:
            f.write("\n".join(make()) + "\n")
        print(path)


if __name__ == "__main__":
    main()
