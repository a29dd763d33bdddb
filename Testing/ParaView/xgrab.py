"""Save the whole X screen ($DISPLAY) as a PNG, with only ctypes + libX11 + zlib.

  python3 xgrab.py out.png
Used for the documentation's screenshot of the ParaView GUI under Xvfb (no ImageMagick/xwd
on the build machines).
"""
import ctypes
import ctypes.util
import struct
import sys
import zlib


class XImage(ctypes.Structure):
    _fields_ = [("width", ctypes.c_int), ("height", ctypes.c_int), ("xoffset", ctypes.c_int),
                ("format", ctypes.c_int), ("data", ctypes.POINTER(ctypes.c_ubyte)),
                ("byte_order", ctypes.c_int), ("bitmap_unit", ctypes.c_int),
                ("bitmap_bit_order", ctypes.c_int), ("bitmap_pad", ctypes.c_int),
                ("depth", ctypes.c_int), ("bytes_per_line", ctypes.c_int),
                ("bits_per_pixel", ctypes.c_int), ("red_mask", ctypes.c_ulong),
                ("green_mask", ctypes.c_ulong), ("blue_mask", ctypes.c_ulong)]


def grab():
    x = ctypes.cdll.LoadLibrary(ctypes.util.find_library("X11") or "libX11.so.6")
    x.XOpenDisplay.restype = ctypes.c_void_p
    x.XDefaultRootWindow.restype = ctypes.c_ulong
    x.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
    x.XGetImage.restype = ctypes.POINTER(XImage)
    x.XGetImage.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_int,
                            ctypes.c_uint, ctypes.c_uint, ctypes.c_ulong, ctypes.c_int]
    x.XDisplayWidth.argtypes = x.XDisplayHeight.argtypes = [ctypes.c_void_p, ctypes.c_int]
    d = x.XOpenDisplay(None)
    if not d:
        raise SystemExit("cannot open the X display")
    w, h = x.XDisplayWidth(d, 0), x.XDisplayHeight(d, 0)
    img = x.XGetImage(d, x.XDefaultRootWindow(d), 0, 0, w, h, 0xFFFFFFFF, 2).contents  # ZPixmap
    if img.bits_per_pixel != 32:
        raise SystemExit("unsupported %d bits per pixel" % img.bits_per_pixel)
    raw = ctypes.string_at(img.data, img.bytes_per_line * h)
    rows = []
    for y in range(h):
        line = raw[y * img.bytes_per_line: y * img.bytes_per_line + 4 * w]
        rgb = bytearray(3 * w)
        rgb[0::3] = line[2::4]
        rgb[1::3] = line[1::4]
        rgb[2::3] = line[0::4]
        rows.append(b"\x00" + bytes(rgb))
    return w, h, b"".join(rows)


def write_png(path, w, h, data):
    def chunk(tag, body):
        return (struct.pack(">I", len(body)) + tag + body
                + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(data, 9)) + chunk(b"IEND", b""))


def painted_fraction(data):
    """Fraction of non-black bytes: the GUI paints nothing while its first render runs."""
    return 1.0 - data.count(0) / float(len(data))


if __name__ == "__main__":
    # xgrab.py out.png [--wait-painted SECONDS]: poll until most of the screen is painted.
    import time
    deadline = time.time() + (float(sys.argv[3]) if len(sys.argv) > 3 else 0.0)
    w, h, data = grab()
    while painted_fraction(data) < 0.5 and time.time() < deadline:
        time.sleep(5)
        w, h, data = grab()
    if painted_fraction(data) >= 0.5 and len(sys.argv) > 3:
        time.sleep(5)  # let the last repaint land
        w, h, data = grab()
    write_png(sys.argv[1], w, h, data)
    print("saved %dx%d screen to %s (%.0f %% painted)" % (w, h, sys.argv[1],
                                                       100 * painted_fraction(data)))
