"""--tiles N: a frame as N windows (rfpt's --region, which renders each with the method's apron, so
its pixels are the whole frame's), and their assembly into the frame's EXR."""
import math
import os
import tempfile


def tile_regions(width, height, n):
    """N windows (x, y, w, h) in a rows x cols grid as square as N allows, row by row."""
    rows = max(r for r in range(1, int(math.isqrt(n)) + 1) if n % r == 0)
    cols = n // rows
    if width < height:
        rows, cols = cols, rows
    if cols > width or rows > height:
        raise ValueError(f"--tiles {n}: a {width}x{height} frame has no {cols}x{rows} grid of windows")
    xs = [width * i // cols for i in range(cols + 1)]
    ys = [height * j // rows for j in range(rows + 1)]
    return [(xs[i], ys[j], xs[i + 1] - xs[i], ys[j + 1] - ys[j]) for j in range(rows) for i in range(cols)]


def _read(OpenEXR, data):
    fd, path = tempfile.mkstemp(suffix=".exr")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        with OpenEXR.File(path, separate_channels=True) as f:
            header = dict(f.header())
            return header, {name: ch.pixels.copy() for name, ch in f.channels().items()}
    finally:
        os.unlink(path)


def assemble(tiles, width, height):
    """tiles: [((x, y, w, h), EXR bytes)]. Returns the EXR bytes of the width x height frame with
    the tiles' channels (the first tile's compression)."""
    import numpy as np
    import OpenEXR

    frame, header = None, None
    for (x, y, w, h), data in tiles:
        hdr, channels = _read(OpenEXR, data)
        if frame is None:
            header = hdr
            frame = {name: np.zeros((height, width) + px.shape[2:], dtype=px.dtype) for name, px in channels.items()}
        if set(channels) != set(frame):
            raise ValueError("the tiles of a frame have different channels")
        for name, px in channels.items():
            if px.shape[:2] != (h, w):
                raise ValueError(f"a tile of {w}x{h} holds {px.shape[1]}x{px.shape[0]} pixels")
            frame[name][y:y + h, x:x + w] = px
    fd, path = tempfile.mkstemp(suffix=".exr")
    os.close(fd)
    try:
        out_header = {"compression": header.get("compression", OpenEXR.ZIP_COMPRESSION), "type": OpenEXR.scanlineimage}
        with OpenEXR.File(out_header, {k: np.ascontiguousarray(v) for k, v in frame.items()}) as f:
            f.write(path)
        with open(path, "rb") as f:
            return f.read()
    finally:
        os.unlink(path)
