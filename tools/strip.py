#!/usr/bin/env python3
"""Joins same-sized RGBA8 PNGs (as cobble writes them) left to right with a
4-pixel white gap: `strip.py OUT.png IN1.png IN2.png ...`. Standard library
only (zlib), so it runs wherever tools/setup-debian.sh has run."""
import struct
import sys
import zlib


def read_png(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit(f"{path}: not a PNG")
    i, idat, w, h = 8, b"", 0, 0
    while i < len(data):
        (n,) = struct.unpack(">I", data[i:i + 4])
        kind, body = data[i + 4:i + 8], data[i + 8:i + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            if (depth, colour) != (8, 6):
                sys.exit(f"{path}: expected 8-bit RGBA")
        elif kind == b"IDAT":
            idat += body
        i += 12 + n
    raw, bpp = zlib.decompress(idat), 4
    stride, rows, prev, j = w * bpp, [], bytearray(w * bpp), 0
    for _ in range(h):
        filt, line = raw[j], bytearray(raw[j + 1:j + 1 + stride])
        j += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if filt == 1:
                line[x] = (line[x] + a) & 255
            elif filt == 2:
                line[x] = (line[x] + b) & 255
            elif filt == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif filt == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[x] = (line[x] + pred) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, rows


def chunk(kind, body):
    crc = zlib.crc32(kind + body) & 0xFFFFFFFF
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    images = [read_png(p) for p in sys.argv[2:]]
    w, h = images[0][0], images[0][1]
    if any((iw, ih) != (w, h) for iw, ih, _ in images):
        sys.exit("images differ in size")
    gap = b"\xff" * 16
    rows = [b"\x00" + gap.join(img[2][y] for img in images) for y in range(h)]
    width = w * len(images) + 4 * (len(images) - 1)
    header = struct.pack(">IIBBBBB", width, h, 8, 6, 0, 0, 0)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
    png += chunk(b"IDAT", zlib.compress(b"".join(rows), 9)) + chunk(b"IEND", b"")
    open(sys.argv[1], "wb").write(png)


if __name__ == "__main__":
    main()
