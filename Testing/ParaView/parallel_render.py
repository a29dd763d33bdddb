"""pvbatch script (any number of MPI ranks): a Wavelet split into pieces, shown as RBF Volume
coloured by the fitted array (RTData); saves a screenshot and the image outlines of the faces
the pieces share (JSON), for TestParallel.py.

  mpirun -np N pvbatch parallel_render.py MODE OUT.png OUT.json [SIZE]
  pvpython parallel_render.py --connect HOST:PORT MODE OUT.png OUT.json [SIZE]

MODE "pieces": RBF Octree Fit on the Wavelet, each rank fitting its piece (the distributed
fit). MODE "whole": one piece per rank, each rank holding the octree of the whole volume but
declaring its piece's box, so that the images may differ only by the rendering and the
compositing. MODE "whole2": the same with two pieces per rank (a vtkPartitionedDataSet of
two octrees, as the parallel reader gives a rank with more pieces than ranks).
"""
import builtins
import json
import os
import sys

# (paraview.simple's star import brings numpy_interface's max/min, global reductions over the
# ranks: only rank 0 runs this script, so they would wait forever; builtins.max/min below.)
from paraview.simple import *  # noqa: F401,F403
from paraview import servermanager as sm
import paraview.simple as pvs

pvs._DisableFirstRenderCameraReset()

args = sys.argv[1:]
server = None
if "--connect" in args:
    i = args.index("--connect")
    server = args[i + 1]
    del args[i:i + 2]
mode, png, faces_json = args[0], args[1], args[2]
size = int(args[3]) if len(args) > 3 else 48
plugin = os.environ.get("RBF_PARAVIEW_PLUGIN", "")
if server:
    # A pvpython client of (mpirun -np N) pvserver: fit and render there, image back here.
    host, port = server.rsplit(":", 1)
    Connect(host, int(port))
    LoadPlugin(plugin, remote=True, ns=globals())
LoadPlugin(plugin, remote=False, ns=globals())

W = H = 256
WHOLE = [0, size - 1, 0, size - 1, 0, size - 1]
THRESHOLD = 0.002

PIECE_SCRIPT = r"""
import builtins
import rbfvolume
from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkStringArray
from vtkmodules.vtkCommonDataModel import vtkHyperTreeGrid
from vtkmodules.vtkCommonExecutionModel import (vtkExtentTranslator,
    vtkStreamingDemandDrivenPipeline as sddp)
from vtkmodules.vtkImagingCore import vtkRTAnalyticSource
info = self.GetOutputInformation(0)
rank = info.Get(sddp.UPDATE_PIECE_NUMBER())
ranks = info.Get(sddp.UPDATE_NUMBER_OF_PIECES())
src = vtkRTAnalyticSource()
src.SetWholeExtent(*WHOLE)
fit = rbfvolume.vtkRBFOctreeFitter()
fit.SetInputConnection(src.GetOutputPort())
fit.SetThresholdModeToGlobalRMS()
fit.SetThreshold(THRESHOLD)
fit.Update()
out = self.GetOutput()
for k in range(PER_RANK):
    et = vtkExtentTranslator()
    et.SetWholeExtent(*WHOLE)
    et.SetNumberOfPieces(ranks * PER_RANK)
    et.SetPiece(rank * PER_RANK + k)
    et.SetGhostLevel(0)
    et.PieceToExtent()
    ext = list(et.GetExtent())
    htg = vtkHyperTreeGrid()
    htg.ShallowCopy(fit.GetOutput())
    fd = htg.GetFieldData()
    for name in ("RBFPieceBounds", "RBFWholeBounds"):
        a = vtkDoubleArray()
        a.SetName(name)
        for v in (ext if name == "RBFPieceBounds" else WHOLE):
            a.InsertNextValue(float(v))
        fd.RemoveArray(name)
        fd.AddArray(a)
    out.SetPartition(k, htg)
"""


if mode == "pieces":
    fit = RBFOctreeFit(Input=Wavelet(WholeExtent=WHOLE))
    fit.Scalars = ["POINTS", "RTData"]
    fit.ThresholdMode = "Global RMS"
    fit.Threshold = THRESHOLD
    PER_RANK = 1
else:
    PER_RANK = 2 if mode == "whole2" else 1
    fit = ProgrammableFilter(Input=Wavelet(WholeExtent=[0, 1, 0, 1, 0, 1]))
    fit.OutputDataSetType = "vtkPartitionedDataSet"
    fit.Script = (PIECE_SCRIPT.replace("WHOLE", repr(WHOLE)).replace("PER_RANK", str(PER_RANK))
                  .replace("THRESHOLD", repr(THRESHOLD)))

view = CreateView("RenderView")
view.ViewSize = [W, H]
view.OrientationAxesVisibility = 0
# ParaView runs FXAA on the composited picture of several ranks, volumes included, but never
# on one rank's volumes (VTK applies it before the volumetric pass): off, for the same pixels.
view.UseFXAA = 0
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
# The whole volume inside the picture: its silhouette and the shared faces' ends are tested.
view.CameraPosition = [c + 1.95 * d, c - 2.55 * d, c + 1.65 * d]
view.CameraViewUp = [0, 0, 1]
view.CameraViewAngle = 30
Render(view)
SaveScreenshot(png, view, ImageResolution=[W, H])
# The colour-by menu (the ColorArrayName domain) offers the fitted array once the view has
# updated the representation.
menu = rep.GetProperty("ColorArrayName").SMProperty.FindDomain("vtkSMArrayListDomain")
menu = [menu.GetString(i) for i in range(menu.GetNumberOfStrings())]
if "RTData" not in menu:
    sys.exit("FAIL: the colour-by menu of RBF Volume lacks RTData: %s" % menu)


def piece_extents(n):
    from vtkmodules.vtkCommonExecutionModel import vtkExtentTranslator
    out = []
    for p in range(n):
        et = vtkExtentTranslator()
        et.SetWholeExtent(*WHOLE)
        et.SetNumberOfPieces(n)
        et.SetPiece(p)
        et.SetGhostLevel(0)
        et.PieceToExtent()
        out.append(list(et.GetExtent()))
    return out


def shared_faces(exts):
    """Rectangles (4 corners) where two pieces' boxes touch."""
    faces = []
    for i, a in enumerate(exts):
        for b in exts[i + 1:]:
            for ax in range(3):
                if a[2 * ax + 1] == b[2 * ax] or b[2 * ax + 1] == a[2 * ax]:
                    v = a[2 * ax + 1] if a[2 * ax + 1] == b[2 * ax] else a[2 * ax]
                    lo = [builtins.max(a[2 * k], b[2 * k]) for k in range(3)]
                    hi = [builtins.min(a[2 * k + 1], b[2 * k + 1]) for k in range(3)]
                    u, w = [k for k in range(3) if k != ax]
                    if lo[u] >= hi[u] or lo[w] >= hi[w]:
                        continue
                    corners = []
                    for cu, cw in ((lo[u], lo[w]), (hi[u], lo[w]), (hi[u], hi[w]), (lo[u], hi[w])):
                        pt = [0.0, 0.0, 0.0]
                        pt[ax], pt[u], pt[w] = v, cu, cw
                        corners.append(pt)
                    faces.append(corners)
    return faces


def to_pixels(view, pts):
    from vtkmodules.vtkRenderingCore import vtkCamera
    cam = vtkCamera()
    cam.SetPosition(view.CameraPosition)
    cam.SetFocalPoint(view.CameraFocalPoint)
    cam.SetViewUp(view.CameraViewUp)
    cam.SetViewAngle(view.CameraViewAngle)
    cam.SetClippingRange(0.1, 1000.0)  # the depth is not used
    m = cam.GetCompositeProjectionTransformMatrix(W / float(H), -1, 1)
    out = []
    for p in pts:
        q = m.MultiplyPoint(list(p) + [1.0])
        out.append([(q[0] / q[3] + 1) * 0.5 * W, (q[1] / q[3] + 1) * 0.5 * H])
    return out


ranks = sm.ActiveConnection.GetNumberOfDataPartitions()
if mode == "pieces":
    # Every rank reports the one octree they fitted together (RBFWholeCount, the same on all
    # ranks: the data information's range over them), and it is the octree a single process
    # fits from the whole Wavelet here, with the same parameters.
    import rbfvolume
    from vtkmodules.vtkImagingCore import vtkRTAnalyticSource
    src = vtkRTAnalyticSource()
    src.SetWholeExtent(*WHOLE)
    alone = rbfvolume.vtkRBFOctreeFitter()
    alone.SetInputConnection(src.GetOutputPort())
    alone.SetThresholdModeToGlobalRMS()
    alone.SetThreshold(THRESHOLD)
    alone.Update()
    whole = fit.GetFieldDataInformation().GetArray("RBFWholeCount")
    counts = whole.GetRange() if whole else None
    if counts is None or counts[0] != counts[1] or counts[0] != alone.GetNumberOfRBFs():
        sys.exit("FAIL: RBFWholeCount over the ranks %s, one process fits %d RBFs"
                 % (counts, alone.GetNumberOfRBFs()))
    print("RBFWholeCount %d on every rank, as one process fits" % counts[0])
faces = [to_pixels(view, f) for f in shared_faces(piece_extents(ranks * PER_RANK))]
with open(faces_json, "w") as f:
    json.dump({"ranks": ranks, "faces": faces, "range": list(rng)}, f)
print("ranks %d, colour range %g..%g, %d shared faces" % (ranks, rng[0], rng[1], len(faces)))
