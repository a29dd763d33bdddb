"""paraview.simple on several MPI ranks: Wavelet -> RBF Octree Fit -> RBF Volume -> PNG.

  mpirun -np 4 pvbatch parallel_pv.py PLUGIN.so OUT.png
  mpirun -np 4 pvserver --server-port=11111 &   pvpython parallel_pv.py PLUGIN.so OUT.png 11111

Each rank fits its piece of the Wavelet (plus ghost samples) and renders its own box;
ParaView's ordered compositing puts the pieces' images together. The picture equals the
one-rank one (the paraview.MPI tests check it). As root, OpenMPI needs
OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; headless machines: xvfb-run -a.
"""
import sys

from paraview.simple import *  # noqa: F401,F403
from paraview import servermanager as sm

if len(sys.argv) not in (3, 4):
    sys.exit(__doc__)
plugin, png = sys.argv[1], sys.argv[2]
if len(sys.argv) == 4:
    Connect("localhost", int(sys.argv[3]))
    LoadPlugin(plugin, remote=True, ns=globals())  # the server fits and renders
LoadPlugin(plugin, remote=False, ns=globals())

fit = RBFOctreeFit(Input=Wavelet(WholeExtent=[-32, 31, -32, 31, -32, 31]))
fit.Scalars = ["POINTS", "RTData"]
fit.Threshold = 0.01

view = GetActiveViewOrCreate("RenderView")
view.ViewSize = [512, 512]
view.OrientationAxesVisibility = 0
# FXAA (on by default) smooths the composited picture of several ranks but a single rank's
# picture before its volumes are drawn: off, N ranks give the one-rank picture.
view.UseFXAA = 0
rep = Show(fit, view)
rep.SetRepresentationType("RBF Volume")
ColorBy(rep, ("POINTS", "RTData"))        # the fitted array, its range over all ranks
lut = GetColorTransferFunction("RTData")
lut.ApplyPreset("Viridis (matplotlib)", True)
lo, hi = lut.RGBPoints[0], lut.RGBPoints[-4]
GetOpacityTransferFunction("RTData").Points = [lo, 0.0, 0.5, 0.0, lo + 0.5 * (hi - lo), 0.0,
                                               0.5, 0.0, hi, 1.0, 0.5, 0.0]
rep.Shade = 1
view.ResetCamera()
cam = GetActiveCamera()
cam.Azimuth(30)
cam.Elevation(25)
Render(view)
SaveScreenshot(png, view, ImageResolution=[512, 512])
print("%d ranks rendered %s (RTData %g..%g)"
      % (sm.ActiveConnection.GetNumberOfDataPartitions(), png, lo, hi))
