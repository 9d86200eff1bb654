"""Which camera each frame of an rfpt camera path has (engine/camera/camera_path.h, .cpp).

The benchmark uses this only to render one reference per distinct pose (held frames share one) and,
with --reference-via view, to write a one-key path at a frame's pose. The renderer's own
interpolation stays the truth: references normally come from `rfpt render --path-frame K`.
"""
import math

CAMERA_EVENTS = ("resize", "method", "threshold")  # change what the configs render: refused
DISPLAY_EVENTS = ("view", "exposure")  # display only: the recorded linear image is unaffected


class PathError(Exception):
    pass


class Key:
    def __init__(self, frame, home, numbers):
        self.frame, self.home = frame, home
        self.pos = tuple(numbers[0:3]) if numbers else None
        self.target = tuple(numbers[3:6]) if numbers else None
        self.fov = numbers[6] if numbers and len(numbers) == 7 else 0.0  # 0: the scene camera's


def parse(text, name):
    keys = {}
    for lineno, raw in enumerate(text.splitlines(), 1):
        words = raw.split("#", 1)[0].split()
        if not words:
            continue
        where = f"{name}:{lineno}"
        try:
            frame = int(words[0])
        except ValueError:
            raise PathError(f"{where}: '{words[0]}' is not a frame number")
        if frame < 0:
            raise PathError(f"{where}: negative frame")
        word = words[1].lower() if len(words) > 1 else ""
        if word in CAMERA_EVENTS:
            raise PathError(f"{where}: '{word}' events change what every config renders; the benchmark "
                            "sets size, method and threshold itself")
        if word in DISPLAY_EVENTS:
            continue
        if word == "home":
            keys[frame] = Key(frame, True, None)
            continue
        try:
            numbers = [float(w) for w in words[1:]]
        except ValueError:
            raise PathError(f"{where}: expected 'FRAME PX PY PZ TX TY TZ [FOV]', 'FRAME home' or an event")
        if len(numbers) not in (6, 7) or not all(math.isfinite(v) for v in numbers):
            raise PathError(f"{where}: a keyframe has 6 or 7 finite numbers after the frame")
        keys[frame] = Key(frame, False, numbers)
    return [keys[f] for f in sorted(keys)]


def signature(keys, frame):
    """Equal for two frames exactly when camera_at() gives them the same camera."""
    before = [k for k in keys if k.frame <= frame]
    if not before or before[-1].home:
        return ("home",)
    a = before[-1]
    after = [k for k in keys if k.frame > frame]
    if not after or after[0].home or frame == a.frame:
        return ("key", a.frame)
    b = after[0]
    return ("between", a.frame, b.frame, frame)


def one_key_line(keys, frame):
    """A path line that gives `frame`'s camera at frame 0 (for rendering it with `rfpt view`)."""
    sig = signature(keys, frame)
    if sig[0] == "home":
        return "0 home"
    by_frame = {k.frame: k for k in keys}
    a = by_frame[sig[1]]
    if sig[0] == "key":
        pos, target, fov = a.pos, a.target, a.fov
    else:
        b = by_frame[sig[2]]
        if (a.fov > 0) != (b.fov > 0):
            raise PathError(f"frame {frame}: interpolating toward the scene camera's field of view needs "
                            "rfpt render --path-frame (--reference-via render)")
        t = (frame - a.frame) / (b.frame - a.frame)
        pos = tuple(x + (y - x) * t for x, y in zip(a.pos, b.pos))
        target = tuple(x + (y - x) * t for x, y in zip(a.target, b.target))
        fov = a.fov + (b.fov - a.fov) * t
    words = [f"{v:.9g}" for v in pos + target] + ([f"{fov:.9g}"] if fov > 0 else [])
    return "0 " + " ".join(words)
