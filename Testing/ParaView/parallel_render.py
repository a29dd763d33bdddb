"""pvbatch script (any number of MPI ranks): fit a Wavelet piece per rank, show it as
RBF Volume coloured by the fitted array, save a screenshot and the piece boxes.

  mpirun -np N pvbatch parallel_render.py OUT.png OUT-boxes.json [SIZE]
"""
import json
import os
import sys

from paraview.simple import *  # noqa: F401,F403
from paraview import servermanager as sm

png, boxes_json = sys.argv[1], sys.argv[2]
size = int(sys.argv[3]) if len(sys.argv) > 3 else 48
plugin = os.environ.get("RBF_PARAVIEW_PLUGIN", "")
LoadPlugin(plugin, remote=False, ns=globals())

W = H = 256
WHOLE = [0, size - 1, 0, size - 1, 0, size - 1]
GHOST = 4
THRESHOLD = 0.004

PIECE_SCRIPT = r"""
import builtins
import rbfvolume
from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkStringArray
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkCommonExecutionModel import (vtkExtentTranslator,
    vtkStreamingDemandDrivenPipeline as sddp)
from vtkmodules.vtkImagingCore import vtkExtractVOI, vtkRTAnalyticSource
info = self.GetOutputInformation(0)
piece = info.Get(sddp.UPDATE_PIECE_NUMBER())
n = info.Get(sddp.UPDATE_NUMBER_OF_PIECES())
whole = WHOLE
et = vtkExtentTranslator()
et.SetWholeExtent(*whole)
et.SetNumberOfPieces(n)
et.SetPiece(piece)
et.SetGhostLevel(0)
et.PieceToExtent()
ext = list(et.GetExtent())
gext = [builtins.max(whole[i], ext[i] - GHOST) if i % 2 == 0
        else builtins.min(whole[i], ext[i] + GHOST)
        for i in range(6)]
src = vtkRTAnalyticSource()
src.SetWholeExtent(*whole)
voi = vtkExtractVOI()
voi.SetInputConnection(src.GetOutputPort())
voi.SetVOI(*gext)
voi.Update()
img = vtkImageData()
img.DeepCopy(voi.GetOutput())
img.SetExtent(0, gext[1] - gext[0], 0, gext[3] - gext[2], 0, gext[5] - gext[4])
img.SetOrigin(gext[0], gext[2], gext[4])
fit = rbfvolume.vtkRBFOctreeFitter()
fit.SetInputData(img)
fit.SetThresholdModeToGlobalRMS()
fit.SetThreshold(THRESHOLD)
fit.Update()
out = self.GetOutput()
out.ShallowCopy(fit.GetOutput())
fd = out.GetFieldData()
for name, vals in (("RBFPieceBounds", ext), ("RBFWholeBounds", whole)):
    a = vtkDoubleArray()
    a.SetName(name)
    for v in vals:
        a.InsertNextValue(float(v))
    fd.RemoveArray(name)
    fd.AddArray(a)
s = vtkStringArray()
s.SetName("RBFArrayName")
s.InsertNextValue("RTData")
fd.AddArray(s)
"""


pieces = ProgrammableFilter(Input=Wavelet(WholeExtent=[0, 1, 0, 1, 0, 1]))
pieces.OutputDataSetType = "vtkHyperTreeGrid"
pieces.Script = (PIECE_SCRIPT.replace("WHOLE", repr(WHOLE)).replace("GHOST", str(GHOST))
                 .replace("THRESHOLD", repr(THRESHOLD)))
fit = pieces

view = CreateView("RenderView")
view.ViewSize = [W, H]
view.OrientationAxesVisibility = 0
view.Background = [0.0, 0.0, 0.0]
if hasattr(view, "UseColorPaletteForBackground"):
    view.UseColorPaletteForBackground = 0
rep = Show(fit, view)
rep.SetRepresentationType("RBF Volume")
ColorBy(rep, ("POINTS", "RTData"))
lut = GetColorTransferFunction("RTData")
lut.ApplyPreset("Cool to Warm", True)
rng = lut.RGBPoints[0], lut.RGBPoints[-4]
pwf = GetOpacityTransferFunction("RTData")
lo, hi = rng
pwf.Points = [lo, 0.0, 0.5, 0.0, lo + 0.4 * (hi - lo), 0.0, 0.5, 0.0, hi, 0.8, 0.5, 0.0]
rep.Shade = 0
c = (WHOLE[1] + WHOLE[0]) / 2.0
d = float(WHOLE[1] - WHOLE[0])
view.CameraFocalPoint = [c, c, c]
view.CameraPosition = [c + 1.3 * d, c - 1.7 * d, c + 1.1 * d]
view.CameraViewUp = [0, 0, 1]
view.CameraViewAngle = 30
Render(view)
SaveScreenshot(png, view, ImageResolution=[W, H])
print("range", rng, "ranks", sm.vtkProcessModule.GetProcessModule().GetNumberOfLocalPartitions())
