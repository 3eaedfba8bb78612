"""A minimal PNG reader for test screenshots: 8-bit greyscale, RGB, grey+alpha or RGBA,
not interlaced (what browsers write), decoded with zlib into rows of pixels. Anything else is
refused with ValueError rather than read wrongly."""

import struct
import zlib
from typing import List, Tuple

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}  # colour type -> samples per pixel


class PngImage:
    def __init__(self, data: bytes):
        if not data.startswith(_SIGNATURE):
            raise ValueError("not a PNG file")
        pos, header, idat = len(_SIGNATURE), None, []
        while pos < len(data):
            length, kind = struct.unpack(">I4s", data[pos:pos + 8])
            body = data[pos + 8:pos + 8 + length]
            pos += 12 + length
            if kind == b"IHDR":
                header = struct.unpack(">IIBBBBB", body)
            elif kind == b"IDAT":
                idat.append(body)
            elif kind == b"IEND":
                break
        if header is None:
            raise ValueError("PNG without IHDR")
        self.width, self.height, depth, colour, _, _, interlace = header
        if depth != 8 or colour not in _CHANNELS or interlace != 0:
            raise ValueError(f"unsupported PNG: depth {depth}, colour type {colour}, "
                             f"interlace {interlace}")
        self.channels = _CHANNELS[colour]
        raw = zlib.decompress(b"".join(idat))
        stride = self.width * self.channels
        self._rows: List[bytearray] = []
        previous = bytearray(stride)
        for y in range(self.height):
            start = y * (stride + 1)
            kind, row = raw[start], bytearray(raw[start + 1:start + 1 + stride])
            self._unfilter(kind, row, previous)
            self._rows.append(row)
            previous = row

    def _unfilter(self, kind: int, row: bytearray, up: bytearray) -> None:
        bpp = self.channels
        if kind == 0:
            return
        for i in range(len(row)):
            a = row[i - bpp] if i >= bpp else 0
            b = up[i]
            if kind == 1:
                row[i] = (row[i] + a) & 0xFF
            elif kind == 2:
                row[i] = (row[i] + b) & 0xFF
            elif kind == 3:
                row[i] = (row[i] + ((a + b) >> 1)) & 0xFF
            elif kind == 4:
                c = up[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                predictor = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                row[i] = (row[i] + predictor) & 0xFF
            else:
                raise ValueError(f"PNG row filter {kind} is not defined")

    def rgb(self, x: int, y: int) -> Tuple[int, int, int]:
        row, i = self._rows[y], x * self.channels
        if self.channels < 3:
            return row[i], row[i], row[i]
        return row[i], row[i + 1], row[i + 2]
