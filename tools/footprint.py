#!/usr/bin/env python3
"""Writes data/textures/footprint.png: an 8-bit single-channel boot print
(sole and heel, soft 2-texel rims), the weights a dynamic stamp presses
with (white = pressed fully). Standard library only."""
import math, struct, zlib, pathlib

W, H = 32, 64

def weight(x, y):
    # (x, y) in texel centres; sole ellipse and heel ellipse, smooth rims.
    u, v = (x + 0.5) / W - 0.5, (y + 0.5) / H
    def ellipse(cx, cy, rx, ry):
        d = math.hypot((u - cx) / rx, (v - cy) / ry)
        return min(1.0, max(0.0, (1.0 - d) * 6.0))
    return max(ellipse(0.0, 0.30, 0.40, 0.25), ellipse(0.0, 0.78, 0.32, 0.16))

rows = b"".join(
    b"\x00" + bytes(round(255 * weight(x, y)) for x in range(W)) for y in range(H)
)
def chunk(kind, data):
    c = kind + data
    return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c))
png = (b"\x89PNG\r\n\x1a\n"
       + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 0, 0, 0, 0))
       + chunk(b"IDAT", zlib.compress(rows, 9))
       + chunk(b"IEND", b""))
out = pathlib.Path(__file__).resolve().parent.parent / "data/textures/footprint.png"
out.write_bytes(png)
print(out)
