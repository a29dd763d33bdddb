"""Helpers shared by the Python and ParaView tests (image statistics, baselines, skipping).

Used from /usr/bin/python3 (vtkmodules) and from pvpython/pvbatch; depends only on
vtkmodules and numpy, never on the code under test.
"""
import os
import sys

SKIP = 125  # ctest SKIP_RETURN_CODE of every test here


def skip(message):
    print("SKIP: " + message)
    sys.exit(SKIP)


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def check(condition, message):
    if not condition:
        fail(message)
    print("ok: " + message)


def output_dir():
    d = os.environ.get("RBF_TEST_OUTPUT_DIR", os.path.join(os.getcwd(), "rbf-test-output"))
    os.makedirs(d, exist_ok=True)
    return d


def data_file(name):
    """Path of a bundled volume in Data/, or None when the checkout lacks it."""
    d = os.environ.get("RBF_TEST_DATA_DIR", "")
    p = os.path.join(d, name)
    return p if d and os.path.exists(p) else None


def read_png(path):
    """RGB(A) image as a float64 numpy array (rows, cols, channels) in [0, 1]."""
    import numpy as np
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy
    if not os.path.exists(path):
        raise IOError("no such image: " + path)
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetScalars())
    return a.reshape(h, w, -1).astype(np.float64) / 255.0


def image_from_vtk(image_data):
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    w, h, _ = image_data.GetDimensions()
    a = vtk_to_numpy(image_data.GetPointData().GetScalars())
    return a.reshape(h, w, -1).astype(np.float64) / 255.0


def rgb(a):
    return a[:, :, :3]


def rmse(a, b):
    import numpy as np
    a, b = rgb(a), rgb(b)
    if a.shape != b.shape:
        return float("inf")
    return float(np.sqrt(np.mean((a - b) ** 2)))


def psnr(a, b):
    import math
    e = rmse(a, b)
    return float("inf") if e == 0 else 20.0 * math.log10(1.0 / e)


def not_blank(a, background, min_fraction=0.02, tol=4.0 / 255.0):
    """Fraction of pixels that differ from the background colour by more than tol."""
    import numpy as np
    diff = np.abs(rgb(a) - np.asarray(background, dtype=np.float64)[None, None, :]).max(axis=2)
    frac = float((diff > tol).mean())
    return frac >= min_fraction, frac


def colour_spread(a):
    """Number of distinct quantised colours (a flat or two-tone image has few)."""
    import numpy as np
    q = (rgb(a) * 31).round().astype(np.int64)
    codes = q[:, :, 0] * 1024 + q[:, :, 1] * 32 + q[:, :, 2]
    return int(np.unique(codes).size)


def compare_baseline(image_path, baseline_name, max_rmse):
    """RMSE of the image against Baseline/<name> (in this folder or RBF_BASELINE_DIR).

    With RBF_UPDATE_BASELINES=1 the image is copied there instead (for a deliberate
    change of the picture; review the new PNG before committing it)."""
    import shutil
    bdir = os.environ.get("RBF_BASELINE_DIR",
                          os.path.join(os.path.dirname(os.path.abspath(__file__)), "Baseline"))
    base = os.path.join(bdir, baseline_name)
    if os.environ.get("RBF_UPDATE_BASELINES") == "1":
        os.makedirs(bdir, exist_ok=True)
        shutil.copyfile(image_path, base)
        print("baseline updated: " + base)
        return 0.0
    if not os.path.exists(base):
        fail("missing baseline " + base + " (run with RBF_UPDATE_BASELINES=1 to create it)")
    e = rmse(read_png(image_path), read_png(base))
    check(e <= max_rmse, "%s: RMSE %.4f against baseline %s (limit %.4f)"
          % (os.path.basename(image_path), e, baseline_name, max_rmse))
    return e


def psnr_foreground(a, b, background, tol=4.0 / 255.0):
    """PSNR over the pixels where either image differs from the background (an image that is
    mostly background otherwise scores high whatever the volume looks like)."""
    import math
    import numpy as np
    bg = np.asarray(background, dtype=np.float64)[None, None, :]
    fa = np.abs(rgb(a) - bg).max(axis=2) > tol
    fb = np.abs(rgb(b) - bg).max(axis=2) > tol
    m = fa | fb
    if not m.any():
        return float("inf"), 0
    e = float(np.sqrt(np.mean((rgb(a)[m] - rgb(b)[m]) ** 2)))
    return (float("inf") if e == 0 else 20.0 * math.log10(1.0 / e)), int(m.sum())


def cell_count(data):
    """Cells of a data object; vtkHyperTreeGrid.GetNumberOfCells exists from VTK 9.2 only, so
    an octree counts its cell-data tuples (one per RBF) on VTK 9.1 too."""
    if data is None:
        return 0
    if data.IsA("vtkHyperTreeGrid"):
        return data.GetCellData().GetNumberOfTuples()
    return data.GetNumberOfCells()
