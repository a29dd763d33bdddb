"""paraview.simple through the RBFVolume plugin: open a .vti, fit, save .rbf, render a PNG.

  pvpython --force-offscreen-rendering fit_and_render_pv.py PLUGIN.so INPUT.vti OUT.rbf OUT.png
  pvbatch fit_and_render_pv.py PLUGIN.so INPUT.vti OUT.rbf OUT.png

PLUGIN.so: <build>/lib/paraview-5.11/plugins/RBFVolume/RBFVolume.so (or leave it out and set
PV_PLUGIN_PATH to its folder). Headless machines: prefix with xvfb-run -a.
"""
import os
import sys

from paraview.simple import *  # noqa: F401,F403

args = sys.argv[1:]
if len(args) == 4:
    LoadPlugin(args.pop(0), remote=False, ns=globals())
if len(args) != 3 or "RBFOctreeFit" not in globals():
    sys.exit(__doc__)
vti, rbf, png = args

image = OpenDataFile(vti)
image.UpdatePipeline()
array = image.PointData.keys()[0]
lo, hi = image.PointData[array].GetRange(0)

fit = RBFOctreeFit(Input=image)          # Filters > Alphabetical > RBF Octree Fit
fit.Scalars = ["POINTS", array]
fit.ThresholdMode = "Global RMS"
fit.Threshold = 0.02                     # 2 % of the value range
fit.UpdatePipeline()
count = fit.FieldData["RBFCount"].GetRange(0)[0]
rms = fit.FieldData["RBFRMSPercent"].GetRange(0)[0]
print("%s: %d RBFs, RMS %.3f %%" % (vti, count, rms))

SaveData(rbf, proxy=fit)                 # File > Save Data, "RBF octree (*.rbf)"

view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [512, 512]
view.OrientationAxesVisibility = 0
rep = Show(fit, view)
rep.SetRepresentationType("RBF Volume")  # the representation menu of the octree
ColorBy(rep, ("CELLS", "Maximum"))
lut = GetColorTransferFunction("Maximum")
lut.ApplyPreset("Cool to Warm", True)
lut.RescaleTransferFunction(lo, hi)
pwf = GetOpacityTransferFunction("Maximum")
pwf.Points = [lo, 0.0, 0.5, 0.0, lo + 0.3 * (hi - lo), 0.0, 0.5, 0.0, hi, 0.5, 0.5, 0.0]
rep.Shade = 1
rep.RBFReconstructionBlend = 8
view.ResetCamera()
cam = GetActiveCamera()
cam.Azimuth(30)
cam.Elevation(20)
Render(view)
SaveScreenshot(png, view, ImageResolution=[512, 512])
print("wrote %s and %s" % (rbf, png))
