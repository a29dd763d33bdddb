"""paraview.simple through the RBFVolume plugin: open a .vti, fit, save .rbf, render a PNG.

  pvpython --force-offscreen-rendering fit_and_render_pv.py PLUGIN.so INPUT.vti OUT.rbf OUT.png
  pvbatch fit_and_render_pv.py PLUGIN.so INPUT.vti OUT.rbf OUT.png

PLUGIN.so: <build>/lib/paraview-5.11/plugins/RBFVolume/RBFVolume.so (or leave it out and set
PV_PLUGIN_PATH to its folder). Headless machines: prefix with xvfb-run -a.

ParaView 5.11 (VTK 9.2) on Debian 12 reads .vti files only with the expat workaround, which
the plugin applies when it loads (librbf_expat_reparse_fix.so in <build>/lib); where it
cannot, the script stops with the cause and the fix (a preload, inside xvfb-run:
xvfb-run -a env LD_PRELOAD=<build>/lib/librbf_expat_reparse_fix.so pvbatch ...).
"""
import os
import sys

from paraview.simple import *  # noqa: F401,F403

FIX = "librbf_expat_reparse_fix.so"


def expat_fix_candidates(plugin):
    """The workaround library in the lib folders above the plugin (or PV_PLUGIN_PATH)."""
    dirs = [os.path.dirname(os.path.abspath(plugin))] if plugin else []
    dirs += [d for d in os.environ.get("PV_PLUGIN_PATH", "").split(os.pathsep) if d]
    # <build>/lib/paraview-5.11/plugins/RBFVolume/RBFVolume.so -> <build>/lib
    return [os.path.normpath(os.path.join(d, "..", "..", "..", FIX)) for d in dirs]


args = sys.argv[1:]
plugin = args[0] if len(args) == 4 else None
if plugin:
    LoadPlugin(args.pop(0), remote=False, ns=globals())
if len(args) != 3 or "RBFOctreeFit" not in globals():
    sys.exit(__doc__)
vti, rbf, png = args

image = OpenDataFile(vti)
if image is None:
    sys.exit("error: ParaView has no reader for %s" % vti)
image.UpdatePipeline()
if image.GetDataInformation().GetNumberOfPoints() == 0 or not image.PointData.keys():
    found = [p for p in expat_fix_candidates(plugin) if os.path.isfile(p)]
    sys.exit("error: reading %s gave no points. If ParaView reported 'not well-formed "
             "(invalid token)', the cause is Debian 12's expat with ParaView 5.11's VTK < 9.3 "
             "(VTK issue 19258), and the plugin %s. Fix: preload the workaround, inside "
             "xvfb-run on a headless machine: xvfb-run -a env LD_PRELOAD=%s pvbatch %s"
             % (vti, "could not apply the workaround" if found else "found no " + FIX,
                found[0] if found else "<build>/lib/" + FIX, " ".join(sys.argv)))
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
ColorBy(rep, ("POINTS", array))          # the fitted array, as for the Volume representation
lut = GetColorTransferFunction(array)
lut.ApplyPreset("Cool to Warm", True)
lut.RescaleTransferFunction(lo, hi)
pwf = GetOpacityTransferFunction(array)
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
