"""Script for the ParaView GUI (paraview --script=...): the scene of the documentation's
screenshot. Environment: RBF_PARAVIEW_PLUGIN (the plugin), RBF_GUI_VTI (a volume)."""
import os

from paraview.simple import *  # noqa: F401,F403

LoadPlugin(os.environ["RBF_PARAVIEW_PLUGIN"], remote=False, ns=globals())
img = XMLImageDataReader(registrationName=os.path.basename(os.environ["RBF_GUI_VTI"]),
                         FileName=[os.environ["RBF_GUI_VTI"]])
img.UpdatePipeline()
array = img.PointData.keys()[0]
fit = RBFOctreeFit(registrationName="RBFOctreeFit1", Input=img)
fit.Scalars = ["POINTS", array]
fit.Threshold = 0.03
Hide(img)
rep = Show(fit)
rep.SetRepresentationType("RBF Volume")
ColorBy(rep, ("CELLS", "Maximum"))
lo, hi = img.PointData[array].GetRange(0)
lut = GetColorTransferFunction("Maximum")
lut.ApplyPreset("Cool to Warm", True)
lut.RescaleTransferFunction(lo, hi)
pwf = GetOpacityTransferFunction("Maximum")
pwf.Points = [lo, 0.0, 0.5, 0.0, lo + 0.3 * (hi - lo), 0.0, 0.5, 0.0, hi, 0.6, 0.5, 0.0]
rep.ScalarOpacityUnitDistance = 3.0
rep.SetScalarBarVisibility(GetActiveView(), True)
view = GetActiveView()
view.CameraPosition = [100, -500, 90]
view.CameraFocalPoint = [100, 100, 70]
view.CameraViewUp = [0, 0, 1]
ResetCamera()
Render()
SetActiveSource(fit)
