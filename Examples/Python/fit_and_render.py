#!/usr/bin/python3
"""VTK Python pipeline: read a .vti, fit an RBF octree, write it as .rbf, render a PNG.

  PYTHONPATH=<build>/lib/python3.11/site-packages /usr/bin/python3 fit_and_render.py \
      INPUT.vti OUTPUT.rbf OUTPUT.png [--rms PERCENT] [--size W H] [--array NAME]

Everything here is plain VTK except the two rbfvolume classes: vtkRBFOctreeFitter
(vtkImageData -> octree as vtkHyperTreeGrid) and vtkRBFVolumeMapper (a vtkVolumeMapper).
Needs a display (xvfb-run -a on a headless machine).
"""
import argparse
import sys

# Importing the package also applies the expat workaround VTK < 9.3's XML reader needs on
# Debian 12 (rbfvolume.EXPAT_FIX_ACTIVE; Docs/Python.md).
import rbfvolume
from rbfvolume import vtkRBFOctreeFitter, vtkRBFOctreeWriter, vtkRBFVolumeMapper

from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkCommonDataModel import vtkDataObject, vtkPiecewiseFunction
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderer,
                                         vtkRenderWindow, vtkVolume, vtkVolumeProperty,
                                         vtkWindowToImageFilter)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the OpenGL render window)
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("input")
    ap.add_argument("rbf")
    ap.add_argument("png")
    ap.add_argument("--rms", type=float, default=2.0,
                    help="target RMS error of the whole volume, %% of the value range")
    ap.add_argument("--size", type=int, nargs=2, default=[512, 512])
    ap.add_argument("--array", default=None, help="point array to fit (default: the scalars)")
    a = ap.parse_args(argv)

    reader = vtkXMLImageDataReader()
    reader.SetFileName(a.input)
    reader.Update()
    image = reader.GetOutput()
    if image.GetNumberOfPoints() == 0:
        print("error: " + rbfvolume.xml_read_hint(a.input))
        return 1
    array = a.array or image.GetPointData().GetArrayName(0)
    if array is None or image.GetPointData().GetArray(array) is None:
        print("error: %s has no point array %s" % (a.input, a.array or "to fit"))
        return 1
    lo, hi = image.GetPointData().GetArray(array).GetRange(0)

    fitter = vtkRBFOctreeFitter()
    fitter.SetInputConnection(reader.GetOutputPort())
    fitter.SetInputArrayToProcess(0, 0, 0, vtkDataObject.FIELD_ASSOCIATION_POINTS, array)
    fitter.SetThresholdModeToGlobalRMS()
    fitter.SetThreshold(a.rms / 100.0)

    def progress(caller, _event):
        sys.stderr.write("\rfitting %3.0f%%" % (100 * caller.GetProgress()))
    fitter.AddObserver(vtkCommand.ProgressEvent, progress)
    fitter.Update()
    sys.stderr.write("\n")
    # (cell data tuples: vtkHyperTreeGrid.GetNumberOfCells is VTK 9.2+, one tuple per RBF)
    if fitter.GetErrorCode() or fitter.GetOutput().GetCellData().GetNumberOfTuples() == 0:
        print("error: the fit failed (see the message above)")
        return 1
    fd = fitter.GetOutput().GetFieldData()
    print("%s: %d RBFs, %d levels, RMS %.3f %%, max %.3f %%" % (
        a.input, fd.GetArray("RBFCount").GetValue(0), fd.GetArray("RBFLevels").GetValue(0),
        fd.GetArray("RBFRMSPercent").GetValue(0), fd.GetArray("RBFMaxPercent").GetValue(0)))

    writer = vtkRBFOctreeWriter()
    writer.SetInputConnection(fitter.GetOutputPort())
    writer.SetFileName(a.rbf)
    if not writer.Write():
        print("error: could not write " + a.rbf)
        return 1

    colour = vtkColorTransferFunction()
    colour.AddRGBPoint(lo, 0.23, 0.30, 0.75)
    colour.AddRGBPoint(0.5 * (lo + hi), 0.87, 0.87, 0.87)
    colour.AddRGBPoint(hi, 0.71, 0.02, 0.15)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(lo, 0.0)
    opacity.AddPoint(lo + 0.3 * (hi - lo), 0.0)
    opacity.AddPoint(hi, 0.5)
    prop = vtkVolumeProperty()
    prop.SetColor(colour)
    prop.SetScalarOpacity(opacity)
    prop.ShadeOn()
    prop.SetInterpolationTypeToLinear()

    mapper = vtkRBFVolumeMapper()
    mapper.SetInputConnection(fitter.GetOutputPort())
    mapper.SetBlend(8)
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    ren = vtkRenderer()
    ren.AddVolume(volume)
    ren.SetBackground(0.1, 0.1, 0.15)
    ren.ResetCamera()
    ren.GetActiveCamera().Azimuth(30)
    ren.GetActiveCamera().Elevation(20)
    ren.ResetCameraClippingRange()
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(*a.size)
    win.AddRenderer(ren)
    win.Render()

    grab = vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.ReadFrontBufferOff()
    png = vtkPNGWriter()
    png.SetInputConnection(grab.GetOutputPort())
    png.SetFileName(a.png)
    png.Write()
    print("wrote %s and %s (%s backend, %.1f ms ray casting)" % (
        a.rbf, a.png, {1: "CPU", 2: "CUDA"}.get(mapper.GetLastUsedBackend(), "?"),
        1000 * mapper.GetLastRenderTime()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
