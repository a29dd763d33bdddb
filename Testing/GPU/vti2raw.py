#!/usr/bin/env python3
# Decode a VTK XML image (.vti, appended raw data, optional zlib, UInt32/UInt64 headers) into
# a raw little-endian array without VTK, optionally resampling z linearly to a new slice
# count (the paper resamples the UNC head's 113 slices to 256). Used to prepare benchmark
# input for a GPU machine that has no VTK:
#   vti2raw.py ct_head_unc.vti head256.raw --zslices 256      -> prints dims, spacing, type
import re, struct, sys, zlib, argparse
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("vti")
ap.add_argument("raw")
ap.add_argument("--zslices", type=int, default=0)
a = ap.parse_args()
data = open(a.vti, "rb").read()
head = data[: data.index(b"<AppendedData")].decode("latin-1")
ext = [int(v) for v in re.search(r'WholeExtent="([^"]+)"', head).group(1).split()]
spacing = [float(v) for v in re.search(r'Spacing="([^"]+)"', head).group(1).split()]
dtype = re.search(r'<DataArray type="(\w+)"', head).group(1)
htype = re.search(r'header_type="(\w+)"', head)
hsize = 8 if htype and htype.group(1) == "UInt64" else 4
compressed = "compressor=" in head
np_t = {"UInt8": np.uint8, "Int8": np.int8, "UInt16": np.uint16, "Int16": np.int16,
        "Int32": np.int32, "UInt32": np.uint32, "Float32": np.float32, "Float64": np.float64}[dtype]
p = data.index(b"_", data.index(b"<AppendedData")) + 1
fmt = "<Q" if hsize == 8 else "<I"
rd = lambda o: struct.unpack_from(fmt, data, o)[0]
if compressed:
    nb, bs, last = rd(p), rd(p + hsize), rd(p + 2 * hsize)
    sizes = [rd(p + (3 + i) * hsize) for i in range(nb)]
    o = p + (3 + nb) * hsize
    chunks = []
    for s in sizes:
        chunks.append(zlib.decompress(data[o : o + s]))
        o += s
    buf = b"".join(chunks)
else:
    n = rd(p)
    buf = data[p + hsize : p + hsize + n]
dims = [ext[1] - ext[0] + 1, ext[3] - ext[2] + 1, ext[5] - ext[4] + 1]
vol = np.frombuffer(buf, dtype=np_t).reshape(dims[2], dims[1], dims[0])
if a.zslices and a.zslices != dims[2]:
    z = np.linspace(0, dims[2] - 1, a.zslices)
    z0 = np.floor(z).astype(int)
    z1 = np.minimum(z0 + 1, dims[2] - 1)
    f = (z - z0)[:, None, None]
    res = vol[z0].astype(np.float64) * (1 - f) + vol[z1].astype(np.float64) * f
    spacing[2] = spacing[2] * (dims[2] - 1) / (a.zslices - 1)
    vol = np.rint(res).astype(np_t) if np.issubdtype(np_t, np.integer) else res.astype(np_t)
    dims[2] = a.zslices
vol.tofile(a.raw)
print("dims %d %d %d spacing %.6g %.6g %.6g type %s range %g %g" % (*dims, *spacing, dtype, vol.min(), vol.max()))
