"""Small image files without bpy or third-party modules: OpenEXR scanline files
(read: uncompressed, ZIPS, ZIP; write: uncompressed float) and 8-bit PNG (write).

Arrays are (H, W, C) with row 0 at the TOP, as in every file format; Blender's
pixel buffers are bottom row first (flip with a[::-1]).
"""
import struct
import zlib

import numpy as np

_EXR_MAGIC = 20000630
_PIXEL_DTYPES = {0: np.dtype("<u4"), 1: np.dtype("<f2"), 2: np.dtype("<f4")}
_LINES_PER_BLOCK = {0: 1, 2: 1, 3: 16}


def _read_cstr(buf, pos):
    end = buf.index(b"\0", pos)
    return buf[pos:end].decode("latin-1"), end + 1


def _parse_channels(value):
    channels, pos = [], 0
    while value[pos:pos + 1] != b"\0":
        name, pos = _read_cstr(value, pos)
        ptype, _plinear, xs, ys = struct.unpack_from("<iB3xii", value, pos)
        pos += 16
        if xs != 1 or ys != 1:
            raise ValueError("EXR: subsampled channel %r is not supported" % name)
        channels.append((name, ptype))
    return channels


def _unzip_block(data, expected):
    raw = np.frombuffer(zlib.decompress(data), dtype=np.uint8)
    if raw.size != expected:
        raise ValueError("EXR: a ZIP block has %d bytes, expected %d" % (raw.size, expected))
    # Undo the predictor: t[0] = raw[0], t[i] = t[i-1] + raw[i] - 128 (mod 256).
    t = (np.cumsum(np.concatenate(([raw[0]], raw[1:].astype(np.int64) - 128))) % 256).astype(np.uint8)
    half = (raw.size + 1) // 2
    out = np.empty_like(t)
    out[0::2] = t[:half]
    out[1::2] = t[half:]
    return out.tobytes()


def _read_header(buf, pos):
    """(attributes {name: raw bytes}, position after the header's terminating null)."""
    attrs = {}
    while buf[pos:pos + 1] != b"\0":
        name, pos = _read_cstr(buf, pos)
        _type, pos = _read_cstr(buf, pos)
        (size,) = struct.unpack_from("<i", buf, pos)
        attrs[name] = buf[pos + 4:pos + 4 + size]
        pos += 4 + size
    return attrs, pos + 1


def _read_part(buf, attrs, offsets, multipart, path):
    """{channel: (H, W) float32} of one scanline part whose chunks start at `offsets`."""
    if attrs.get("type", b"scanlineimage\0").rstrip(b"\0") != b"scanlineimage":
        raise ValueError("%s: tiled or deep EXR parts are not supported" % path)
    channels = _parse_channels(attrs["channels"])
    compression = attrs["compression"][0]
    if compression not in _LINES_PER_BLOCK:
        raise ValueError("%s: EXR compression %d is not supported (use none, zips or zip)" % (path, compression))
    xmin, ymin, xmax, ymax = struct.unpack("<iiii", attrs["dataWindow"])
    width, height = xmax - xmin + 1, ymax - ymin + 1
    lines = _LINES_PER_BLOCK[compression]
    out = {name: np.empty((height, width), dtype=np.float32) for name, _ in channels}
    for off in offsets:
        off += 4 if multipart else 0  # a multi-part chunk starts with its part number
        y, size = struct.unpack_from("<ii", buf, off)
        data = buf[off + 8:off + 8 + size]
        row0 = y - ymin
        nrows = min(lines, height - row0)
        expected = sum(_PIXEL_DTYPES[t].itemsize for _, t in channels) * width * nrows
        if compression != 0 and size < expected:
            data = _unzip_block(data, expected)
        p = 0
        for r in range(nrows):
            for name, t in channels:
                dt = _PIXEL_DTYPES[t]
                n = dt.itemsize * width
                out[name][row0 + r] = np.frombuffer(data, dtype=dt, count=width, offset=p)
                p += n
    return out


def read_exr(path):
    """{channel name: (H, W) float32 array}, row 0 at the top, from a scanline EXR, single or
    multi-part (Blender 5 writes multilayer files as one part per layer: a channel of part P
    named C is returned as "P.C")."""
    with open(path, "rb") as f:
        buf = f.read()
    magic, version = struct.unpack_from("<ii", buf, 0)
    if magic != _EXR_MAGIC:
        raise ValueError("%s: not an OpenEXR file" % path)
    if version & 0x200 or version & 0x800:
        raise ValueError("%s: tiled or deep EXR files are not supported" % path)
    multipart = bool(version & 0x1000)
    headers, pos = [], 8
    while True:
        attrs, pos = _read_header(buf, pos)
        headers.append(attrs)
        if not multipart or buf[pos:pos + 1] == b"\0":
            break
    pos += 1 if multipart else 0
    out = {}
    for attrs in headers:
        ymin, ymax = struct.unpack("<iiii", attrs["dataWindow"])[1::2]
        lines = _LINES_PER_BLOCK.get(attrs["compression"][0], 1)
        nblocks = (ymax - ymin + lines) // lines
        offsets = struct.unpack_from("<%dQ" % nblocks, buf, pos)
        pos += 8 * nblocks
        part = _read_part(buf, attrs, offsets, multipart, path)
        prefix = attrs["name"].rstrip(b"\0").decode("latin-1") + "." if multipart and "name" in attrs else ""
        for name, array in part.items():
            out[name if "." in name or not prefix else prefix + name] = array
    return out


def write_exr(path, channels):
    """Writes {name: (H, W) array} as an uncompressed float32 scanline EXR."""
    names = sorted(channels)
    arrays = [np.ascontiguousarray(channels[n], dtype="<f4") for n in names]
    height, width = arrays[0].shape

    def attr(name, type_, value):
        return name.encode() + b"\0" + type_.encode() + b"\0" + struct.pack("<i", len(value)) + value

    chlist = b"".join(n.encode() + b"\0" + struct.pack("<iB3xii", 2, 0, 1, 1) for n in names) + b"\0"
    box = struct.pack("<iiii", 0, 0, width - 1, height - 1)
    header = (struct.pack("<ii", _EXR_MAGIC, 2) + attr("channels", "chlist", chlist)
              + attr("compression", "compression", b"\0") + attr("dataWindow", "box2i", box)
              + attr("displayWindow", "box2i", box) + attr("lineOrder", "lineOrder", b"\0")
              + attr("pixelAspectRatio", "float", struct.pack("<f", 1.0))
              + attr("screenWindowCenter", "v2f", struct.pack("<ff", 0.0, 0.0))
              + attr("screenWindowWidth", "float", struct.pack("<f", 1.0)) + b"\0")
    line_bytes = 4 * width * len(names)
    first = len(header) + 8 * height
    offsets = struct.pack("<%dQ" % height, *[first + y * (8 + line_bytes) for y in range(height)])
    stacked = np.stack(arrays, axis=1)  # (H, C, W)
    with open(path, "wb") as f:
        f.write(header)
        f.write(offsets)
        for y in range(height):
            f.write(struct.pack("<ii", y, line_bytes))
            f.write(stacked[y].tobytes())


def write_png(path, rgb8):
    """Writes an (H, W, 3) or (H, W, 4) uint8 array as a PNG."""
    a = np.ascontiguousarray(rgb8, dtype=np.uint8)
    h, w, c = a.shape
    color_type = {3: 2, 4: 6}[c]
    raw = b"".join(b"\0" + a[y].tobytes() for y in range(h))

    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, color_type, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 6)))
        f.write(chunk(b"IEND", b""))


def read_png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("%s: not a PNG file" % path)
    return struct.unpack(">II", head[16:24])
