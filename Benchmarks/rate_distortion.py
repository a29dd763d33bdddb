#!/usr/bin/env python3
"""Rate-distortion benchmark: the RBF octree against ZFP fixed rate, in one run.

For each volume and each RMS target the octree is fitted with ``rbf fit --rms``, evaluated on
the input's grid by vtkRBFOctreeSampler (the exact evaluator), and its error measured against
the input, in % of the input's value range. Its size is given two ways, in bits per input
voxel: the file's nodes (``rbf info``; compact nodes, the fitter's default encoding), and
everything the renderer holds (``rbf info``'s render-memory line: the decoded 32-byte nodes
and the skip grid). Beside it ZFP 1.0 (``zfpy`` from PyPI, installed by this script
into a venv of its own) compresses the same float32 array at fixed rates.

Run with Debian's Python (it sees vtkmodules) and a build of this project:

    /usr/bin/python3 Benchmarks/rate_distortion.py --build build [--quick] [--plot rd.png]
        [--refit 0,10]

Each target is fitted once per ``--refit`` iteration count (default 0 and 10: without and
with the joint least-squares refit of the weights), so the table compares them in one run.

Volumes come from ../shared/data (``--data``); missing ones are skipped with a message.
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys
import time

import numpy as np

VOLUMES = {
    # name: (file, z slices to resample to (0 = as is), what, RMS targets in % of the range)
    "head": ("ct_head_unc.vti", 256, "UNC head CT 256^3 (113 slices resampled)",
             [1.5, 1.75, 2.5, 4]),
    # The lossy preview of R-M: even full refinement stops near 5.1 % RMS (README).
    "rm": ("richtmyer_meshkov_256x256x240.vti", 0, "Richtmyer-Meshkov entropy 256x256x240",
           [5.5, 6.5, 8, 10]),
    "stent": ("stent.vti", 0, "CT angiography with stent 128x128x256", [1.5, 2, 3, 4]),
    "neghip": ("neghip.vti", 0, "neghip electron probability (simulation) 66^3",
               [2, 3, 4, 6]),
}

ZFP_SCRIPT = r"""
import json, sys, numpy as np, zfpy
a = np.load(sys.argv[1]); lo, hi = float(a.min()), float(a.max()); out = []
for rate in [float(r) for r in sys.argv[2].split(',')]:
    c = zfpy.compress_numpy(a, rate=rate); d = zfpy.decompress_numpy(c).astype(np.float64)
    e = d - a.astype(np.float64)
    out.append(dict(rate=rate, bpv=len(c) * 8.0 / a.size,
                    rms=100 * float(np.sqrt(np.mean(e * e))) / (hi - lo),
                    max=100 * float(np.abs(e).max()) / (hi - lo)))
print(json.dumps(out))
"""


def import_project(build):
    site = glob.glob(os.path.join(build, "lib", "python3*", "site-packages"))
    if not site:
        sys.exit("no Python package in %s (build with RBF_WRAP_PYTHON)" % build)
    sys.path.insert(0, site[0])
    import rbfvolume  # noqa: F401  (applies the expat workaround for the .vti reader)
    return rbfvolume


def read_vti(path):
    from vtkmodules.vtkIOXML import vtkXMLImageDataReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    r = vtkXMLImageDataReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    arr = img.GetPointData().GetScalars()
    if arr is None:
        sys.exit("%s: no scalars" % path)
    nx, ny, nz = img.GetDimensions()
    return vtk_to_numpy(arr).reshape(nz, ny, nx), list(img.GetSpacing())


def resample_z(vol, spacing, slices):
    """Linear interpolation between slices (what the paper did to the UNC head)."""
    nz = vol.shape[0]
    z = np.linspace(0, nz - 1, slices)
    z0 = np.floor(z).astype(int)
    z1 = np.minimum(z0 + 1, nz - 1)
    f = (z - z0)[:, None, None]
    res = vol[z0].astype(np.float64) * (1 - f) + vol[z1].astype(np.float64) * f
    spacing = spacing[:2] + [spacing[2] * (nz - 1) / (slices - 1)]
    return np.rint(res).astype(vol.dtype), spacing


def write_vti(path, vol, spacing):
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter
    from vtkmodules.util.numpy_support import numpy_to_vtk
    img = vtkImageData()
    img.SetDimensions(vol.shape[2], vol.shape[1], vol.shape[0])
    img.SetSpacing(spacing)
    a = numpy_to_vtk(np.ascontiguousarray(vol).ravel(), deep=1)
    a.SetName("scalars")
    img.GetPointData().SetScalars(a)
    w = vtkXMLImageDataWriter()
    w.SetFileName(path + ".part")
    w.SetInputData(img)
    if not w.Write():
        sys.exit("cannot write " + path)
    os.replace(path + ".part", path)


def sample_octree(path):
    from rbfvolume import vtkRBFOctreeReader, vtkRBFOctreeSampler
    from vtkmodules.util.numpy_support import vtk_to_numpy
    r = vtkRBFOctreeReader()
    r.SetFileName(path)
    s = vtkRBFOctreeSampler()
    s.SetInputConnection(r.GetOutputPort())
    s.Update()
    img = s.GetOutput()
    nx, ny, nz = img.GetDimensions()
    return vtk_to_numpy(img.GetPointData().GetScalars()).reshape(nz, ny, nx)


def octree_bytes(rbf, path):
    """(node bytes, render-memory bytes or None) from ``rbf info``."""
    info = subprocess.run([rbf, "info", path], capture_output=True, text=True, check=True).stdout
    nodes = int(re.search(r"(\d+) bytes of nodes", info).group(1))
    m = re.search(r"render memory:\s*([\d.]+)\s*MiB", info)
    return nodes, (float(m.group(1)) * 1048576 if m else None)


def zfp_rows(work, vol, rates):
    venv = os.path.join(work, "zfp-venv")
    py = os.path.join(venv, "bin", "python")
    if not os.path.exists(py):
        try:
            subprocess.run([sys.executable, "-m", "venv", venv], check=True)
            subprocess.run([py, "-m", "pip", "install", "-q", "zfpy", "numpy"], check=True)
        except (subprocess.CalledProcessError, OSError) as e:
            print("ZFP: unavailable (%s)" % e)
            return []
    npy = os.path.join(work, "zfp-input.npy")
    np.save(npy, vol.astype(np.float32))
    out = subprocess.run([py, "-c", ZFP_SCRIPT, npy, ",".join(str(r) for r in rates)],
                         capture_output=True, text=True)
    os.remove(npy)
    if out.returncode:
        print("ZFP: failed: " + out.stderr.strip())
        return []
    return json.loads(out.stdout)


def measure_volume(name, args, rbf):
    fname, slices, what, targets = VOLUMES[name]
    src = os.path.join(args.data, fname)
    if not os.path.exists(src):
        print("%s: skipped (%s not found)" % (name, src))
        return []
    vol, spacing = read_vti(src)
    if slices and vol.shape[0] != slices:
        vol, spacing = resample_z(vol, spacing, slices)
        src = os.path.join(args.work, name + ".vti")
        if not os.path.exists(src):
            write_vti(src, vol, spacing)
    ref = vol.astype(np.float64)
    lo, hi = float(ref.min()), float(ref.max())
    voxels = ref.size
    rows = []
    if args.quick and not args.targets:
        targets = [targets[0], targets[-1]]
    for refit in args.refit:
        for target in args.targets or targets:
            out = os.path.join(args.work, "%s-rms%g-refit%d.rbf" % (name, target, refit))
            t0 = time.time()
            if not os.path.exists(out):
                subprocess.run([rbf, "fit", src, "-o", out, "--rms", str(target), "--refit",
                                str(refit)], check=True, stdout=subprocess.DEVNULL)
            fit_s = time.time() - t0
            e = sample_octree(out).astype(np.float64) - ref
            nodes, render = octree_bytes(rbf, out)
            method = "RBF octree" + (", refit %d" % refit if refit else "")
            rows.append(dict(volume=name, method=method, setting="--rms %g%%" % target,
                             bpv=nodes * 8.0 / voxels,
                             render_bpv=None if render is None else render * 8.0 / voxels,
                             rms=100 * float(np.sqrt(np.mean(e * e))) / (hi - lo),
                             max=100 * float(np.abs(e).max()) / (hi - lo), fit_s=fit_s))
    for z in zfp_rows(args.work, vol, args.rates):
        rows.append(dict(volume=name, method="ZFP fixed rate", setting="rate %g" % z["rate"],
                         bpv=z["bpv"], render_bpv=z["bpv"], rms=z["rms"], max=z["max"],
                         fit_s=None))
    raw_bits = vol.dtype.itemsize * 8
    print("%s: %s, %d voxels, raw %d bits per voxel" % (name, what, voxels, raw_bits))
    return rows


def print_table(rows):
    print("\n| volume | method | setting | bits/voxel (file nodes) | bits/voxel (render memory) "
          "| RMS % of range | max % of range | fit s |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        rb = "-" if r["render_bpv"] is None else "%.3f" % r["render_bpv"]
        fs = "-" if r["fit_s"] is None else "%.1f" % r["fit_s"]
        print("| %s | %s | %s | %.3f | %s | %.3f | %.2f | %s |" % (
            r["volume"], r["method"], r["setting"], r["bpv"], rb, r["rms"], r["max"], fs))


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    vols = list(dict.fromkeys(r["volume"] for r in rows))
    fig, axes = plt.subplots(1, len(vols), figsize=(4 * len(vols), 3.4), squeeze=False)
    for ax, v in zip(axes[0], vols):
        methods = list(dict.fromkeys(r["method"] for r in rows if r["method"] != "ZFP fixed rate"))
        curves = []
        for m in methods:
            curves.append((m, "bpv", "o-", m + ", file (compact nodes)"))
            curves.append((m, "render_bpv", "o:", m + ", render memory"))
        curves.append(("ZFP fixed rate", "bpv", "s--", "ZFP fixed rate"))
        for method, key, style, label in curves:
            pts = sorted((r[key], r["rms"]) for r in rows
                         if r["volume"] == v and r["method"] == method and r[key] is not None)
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=label)
        ax.set_title(v)
        ax.set_xlabel("bits per voxel")
        ax.set_ylabel("RMS error, % of range")
        ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path + ".part.png", dpi=90)
    os.replace(path + ".part.png", path)
    print("plot: " + path)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", required=True, help="build directory of this project")
    ap.add_argument("--data", default=os.path.join(here, "..", "..", "shared", "data"))
    ap.add_argument("--work", default="rd-work", help="fits and the ZFP venv are cached here")
    ap.add_argument("--volumes", default="head,rm,stent,neghip")
    ap.add_argument("--targets", help="RMS targets, %% of range (default: per volume)")
    ap.add_argument("--rates", default="0.5,1,2,4", help="ZFP fixed rates, bits per value")
    ap.add_argument("--refit", default="0,10",
                    help="rbf fit --refit iteration counts, each fitted at every target")
    ap.add_argument("--quick", action="store_true",
                    help="the first and last target of each volume, rates 1 and 2")
    ap.add_argument("--plot", help="write RMS against bits per voxel to this PNG")
    args = ap.parse_args()
    if args.quick:
        args.rates = "1,2"
    args.targets = [float(t) for t in args.targets.split(",")] if args.targets else None
    args.rates = [float(r) for r in args.rates.split(",")]
    args.refit = [int(r) for r in args.refit.split(",")]
    args.build = os.path.abspath(args.build)
    rbf = os.path.join(args.build, "bin", "rbf")
    if not os.path.exists(rbf):
        sys.exit("%s not found" % rbf)
    os.makedirs(args.work, exist_ok=True)
    import_project(args.build)
    rows = []
    for name in args.volumes.split(","):
        if name not in VOLUMES:
            sys.exit("unknown volume %s (one of %s)" % (name, ",".join(VOLUMES)))
        rows += measure_volume(name, args, rbf)
    if not rows:
        print("SKIP: no volume found under " + args.data)
        return 0
    print_table(rows)
    if args.plot:
        plot(rows, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
