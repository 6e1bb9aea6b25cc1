"""A minimal OpenEXR writer: one part, scanlines, no compression, 32-bit float R, G, B.

Blender's Image.save() writes float images display-encoded, so cropped lightmaps are written here.
"""

import struct

import numpy as np

FLOAT_PIXELS = 2


def attribute(name, kind, value):
    return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(value)) + value


def write_rgb_exr(path, pixels):
    """Writes PIXELS, (height, width, >= 3) linear floats with row 0 at the bottom (Blender's order)."""
    height, width = pixels.shape[:2]
    channels = b"".join(name + b"\0" + struct.pack("<iB3xii", FLOAT_PIXELS, 0, 1, 1)
                        for name in (b"B", b"G", b"R")) + b"\0"  # EXR lists channels by name
    window = struct.pack("<iiii", 0, 0, width - 1, height - 1)
    header = (struct.pack("<ii", 20000630, 2)
              + attribute("channels", "chlist", channels)
              + attribute("compression", "compression", b"\0")
              + attribute("dataWindow", "box2i", window)
              + attribute("displayWindow", "box2i", window)
              + attribute("lineOrder", "lineOrder", b"\0")
              + attribute("pixelAspectRatio", "float", struct.pack("<f", 1.0))
              + attribute("screenWindowCenter", "v2f", struct.pack("<ff", 0.0, 0.0))
              + attribute("screenWindowWidth", "float", struct.pack("<f", 1.0))
              + b"\0")
    line_bytes = 3 * 4 * width
    first_line = len(header) + 8 * height
    offsets = first_line + np.arange(height, dtype=np.uint64) * (8 + line_bytes)
    rgb = np.asarray(pixels[::-1, :, :3], dtype="<f4")  # EXR's first scanline is the top row
    with open(path, "wb") as exr:
        exr.write(header)
        exr.write(offsets.astype("<u8").tobytes())
        for y in range(height):
            exr.write(struct.pack("<ii", y, line_bytes))
            exr.write(rgb[y, :, ::-1].T.tobytes())  # B, then G, then R, each a whole scanline
