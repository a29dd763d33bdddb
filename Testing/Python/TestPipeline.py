"""A plain VTK Python pipeline with /usr/bin/python3: fit, write, read back, sample, render,
each checked against an independent truth.

Data: a sum of anisotropic Gaussians (known analytically) on a non-cubic grid with a
non-unit spacing and an origin, and, when the checkout has it, the bundled CT Data/headsq.vti.
- fit: the octree's field data (RBF count, levels, errors) is consistent;
- write + read: the file reads back to the same octree (every exact cell array equal);
- sample: vtkRBFOctreeSampler at the input's points; its RMS against the input (computed
  here with numpy) equals the fitter's reported RMS, and against the analytic function it
  is within the target;
- render: vtkRBFVolumeMapper on the read-back octree and VTK's own
  vtkFixedPointVolumeRayCastMapper on the original image, same camera, transfer functions
  and sample distance: PSNR >= 25 dB, not blank, close to the baseline.
"""
import math
import os

import numpy as np

import rbftesting as t

from vtkmodules.vtkCommonDataModel import vtkDataObject, vtkImageData, vtkPiecewiseFunction
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderer,
                                         vtkRenderWindow, vtkVolume, vtkVolumeProperty,
                                         vtkWindowToImageFilter)
from vtkmodules.vtkRenderingVolume import vtkFixedPointVolumeRayCastMapper
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy

import rbfvolume

out = t.output_dir()


def gaussians_image():
    dims = (48, 40, 36)
    origin = (-3.0, 1.0, 10.0)
    spacing = (0.5, 0.6, 0.7)
    blobs = [  # centre (world), sigma (world), weight
        ((5.0, 12.0, 20.0), (3.0, 2.0, 4.0), 1.0),
        ((14.0, 18.0, 26.0), (2.0, 3.5, 2.5), 0.7),
        ((9.0, 7.0, 16.0), (4.0, 2.5, 2.0), -0.4),
    ]
    x = origin[0] + spacing[0] * np.arange(dims[0])
    y = origin[1] + spacing[1] * np.arange(dims[1])
    z = origin[2] + spacing[2] * np.arange(dims[2])
    Z, Y, X = np.meshgrid(z, y, x, indexing="ij")
    f = np.zeros_like(X)
    for c, s, w in blobs:
        f += w * np.exp(-((X - c[0]) ** 2 / (2 * s[0] ** 2) + (Y - c[1]) ** 2 / (2 * s[1] ** 2)
                          + (Z - c[2]) ** 2 / (2 * s[2] ** 2)))
    img = vtkImageData()
    img.SetDimensions(*dims)
    img.SetOrigin(*origin)
    img.SetSpacing(*spacing)
    a = numpy_to_vtk(f.ravel().astype(np.float32), deep=1)
    a.SetName("f")
    img.GetPointData().SetScalars(a)
    return img, f.ravel()


def values(image, name=None):
    pd = image.GetPointData()
    arr = pd.GetArray(name) if name else pd.GetScalars()
    return vtk_to_numpy(arr).astype(np.float64).ravel()


def field(htg, name):
    return htg.GetFieldData().GetArray(name).GetValue(0)


def render(mapper, image_range, size=(256, 256), name="x"):
    lo, hi = image_range
    colour = vtkColorTransferFunction()
    colour.AddRGBPoint(lo, 0.1, 0.2, 0.9)
    colour.AddRGBPoint(lo + 0.5 * (hi - lo), 0.2, 0.9, 0.3)
    colour.AddRGBPoint(hi, 0.95, 0.2, 0.1)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(lo, 0.0)
    opacity.AddPoint(lo + 0.4 * (hi - lo), 0.0)
    opacity.AddPoint(hi, 0.8)
    prop = vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    prop.SetInterpolationTypeToLinear()
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren = vtkRenderer()
    ren.SetBackground(0, 0, 0)
    ren.AddVolume(volume)
    ren.ResetCamera()
    cam = ren.GetActiveCamera()
    cam.Azimuth(35)
    cam.Elevation(25)
    ren.ResetCameraClippingRange()
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(*size)
    win.AddRenderer(ren)
    win.Render()
    grab = vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.ReadFrontBufferOff()
    grab.Update()
    png = os.path.join(out, "pipeline-%s.png" % name)
    w = vtkPNGWriter()
    w.SetInputConnection(grab.GetOutputPort())
    w.SetFileName(png)
    w.Write()
    return png


def case(name, image, truth=None, rms_target=1.0, min_foreground_psnr=28.0):
    print("---- %s ----" % name)
    data = values(image)
    lo, hi = float(data.min()), float(data.max())
    fitter = rbfvolume.vtkRBFOctreeFitter()
    fitter.SetInputData(image)
    fitter.SetInputArrayToProcess(0, 0, 0, vtkDataObject.FIELD_ASSOCIATION_POINTS,
                                  image.GetPointData().GetScalars().GetName())
    fitter.SetThresholdModeToGlobalRMS()
    fitter.SetThreshold(rms_target / 100.0)
    fitter.SetBlend(8)
    fitter.Update()
    htg = fitter.GetOutput()
    count = int(field(htg, "RBFCount"))
    rms_reported = field(htg, "RBFRMSPercent")
    print("%s: %d RBFs, %d levels, RMS %.4f %%, max %.4f %%" % (
        name, count, field(htg, "RBFLevels"), rms_reported, field(htg, "RBFMaxPercent")))
    t.check(count == t.cell_count(htg) and count >= 1, "%s: one cell per RBF" % name)
    t.check(rms_reported <= rms_target * 1.0001, "%s: the fit meets its %.2f %% RMS target"
            % (name, rms_target))

    rbf_path = os.path.join(out, "pipeline-%s.rbf" % name)
    writer = rbfvolume.vtkRBFOctreeWriter()
    writer.SetInputConnection(fitter.GetOutputPort())
    writer.SetFileName(rbf_path)
    # The file holds compact nodes (the fitter's default encoding) and the fitter's skip grid
    # (its section, the field data RBFSkipGrid): RBFFileBytes says its size.
    grid = htg.GetFieldData().GetAbstractArray("RBFSkipGrid")
    grid_bytes = grid.GetNumberOfValues() if grid else 0
    t.check(writer.Write() == 1 and os.path.getsize(rbf_path) == field(htg, "RBFFileBytes")
            and grid_bytes > 44 and os.path.getsize(rbf_path) - grid_bytes < 576 + 13 * count,
            "%s: wrote %s (%d bytes)" % (name, rbf_path, os.path.getsize(rbf_path)))
    reader = rbfvolume.vtkRBFOctreeReader()
    reader.SetFileName(rbf_path)
    reader.Update()
    back = reader.GetOutput()
    t.check(t.cell_count(back) == count, "%s: read back %d RBFs" % (name, count))
    # The exact stored codes, node by node: the tree's BFS order is the global index.
    for arr in ("CentreCode", "BoundCode", "OctreeSigma", "w0", "w1"):
        a = vtk_to_numpy(htg.GetCellData().GetArray(arr))
        b = vtk_to_numpy(back.GetCellData().GetArray(arr))
        t.check(a.shape == b.shape and np.array_equal(a, b), "%s: %s identical after the round trip"
                % (name, arr))

    sampler = rbfvolume.vtkRBFOctreeSampler()
    sampler.SetInputConnection(reader.GetOutputPort())
    sampler.SetBlend(8)
    sampler.Update()
    s_img = sampler.GetOutput()
    t.check(s_img.GetDimensions() == image.GetDimensions(), "%s: sampler output has the input's dims"
            % name)
    t.check(np.allclose(s_img.GetOrigin(), image.GetOrigin()) and
            np.allclose(s_img.GetSpacing(), image.GetSpacing()),
            "%s: sampler output has the input's origin and spacing" % name)
    sampled = values(s_img)
    rms_here = 100.0 * math.sqrt(np.mean((sampled - data) ** 2)) / (hi - lo)
    print("%s: RMS of sampler vs input (numpy) %.6f %%, reported %.6f %%" % (name, rms_here,
                                                                           rms_reported))
    t.check(abs(rms_here - rms_reported) <= 1e-6 * max(1.0, rms_reported) + 1e-4,
            "%s: the reported RMS is the sampler's RMS against the input" % name)
    if truth is not None:
        rms_truth = 100.0 * math.sqrt(np.mean((sampled - truth) ** 2)) / (hi - lo)
        t.check(rms_truth <= rms_target * 1.05, "%s: RMS against the analytic function %.4f %%"
                % (name, rms_truth))

    mapper = rbfvolume.vtkRBFVolumeMapper()
    mapper.SetInputConnection(reader.GetOutputPort())
    mapper.SetBlend(8)
    ref = vtkFixedPointVolumeRayCastMapper()
    ref.SetInputData(image)
    step = 0.5 * min(image.GetSpacing())
    ref.SetSampleDistance(step)
    ref.SetAutoAdjustSampleDistances(0)
    mapper.SetSampleDistance(step)
    mapper.SetAutoAdjustSampleDistances(0)
    png = render(mapper, (lo, hi), name=name)
    png_ref = render(ref, (lo, hi), name=name + "-vtk")
    used = mapper.GetLastUsedBackend()
    t.check(used in (1, 2), "%s: drawn by the %s backend" % (name, {1: "CPU", 2: "CUDA"}.get(used)))
    img, ref_img = t.read_png(png), t.read_png(png_ref)
    ok, frac = t.not_blank(img, (0, 0, 0))
    t.check(ok, "%s: not blank (%.1f %% of pixels)" % (name, 100 * frac))
    p = t.psnr(img, ref_img)
    print("%s: PSNR vs vtkFixedPointVolumeRayCastMapper on the input: %.2f dB" % (name, p))
    t.check(p >= 25.0, "%s: PSNR %.1f dB >= 25" % (name, p))
    pf, n = t.psnr_foreground(img, ref_img, (0, 0, 0))
    print("%s: PSNR over the %d pixels showing the volume: %.2f dB" % (name, n, pf))
    t.check(pf >= min_foreground_psnr, "%s: foreground PSNR %.1f dB >= %.0f"
            % (name, pf, min_foreground_psnr))
    t.compare_baseline(png, "Pipeline-%s.png" % name, 0.03)

    # A coarser skip grid (less memory) through the wrapped API: the same picture.
    t.check(mapper.GetSkipGridDepth() == 6, "%s: SkipGridDepth defaults to 6" % name)
    full = mapper.GetVolumeMemorySize()
    mapper.SetSkipGridDepth(2)
    png2 = render(mapper, (lo, hi), name=name + "-grid2")
    same = np.array_equal(t.read_png(png2), img)
    t.check(same, "%s: SkipGridDepth 2 renders the same pixels" % name)
    t.check(mapper.GetVolumeMemorySize() < full, "%s: SkipGridDepth 2 holds less (%d < %d bytes)"
            % (name, mapper.GetVolumeMemorySize(), full))


img, truth = gaussians_image()
case("gaussians", img, truth, rms_target=1.0)
ct = t.data_file("headsq.vti")
if ct:
    r = vtkXMLImageDataReader()
    r.SetFileName(ct)
    r.Update()
    # A 3 % RMS fit of a CT loses fine detail the raw rendering shows: a lower bar.
    case("headsq", r.GetOutput(), None, rms_target=3.0, min_foreground_psnr=18.0)
else:
    print("note: Data/headsq.vti is not in this checkout; the CT case is skipped")
print("DONE")
