"""Bad input through the ParaView plugin (run by RunExpect.py, which checks the messages):
a 3-component array with a component that does not exist, an empty image, NaN samples, a
corrupt / truncated / random .rbf. Each gives an error message and an empty output; the
session goes on (a valid fit afterwards works) and the process exits normally.
"""
import os
import sys

from paraview.simple import *  # noqa: F401,F403

plugin = os.environ["RBF_PARAVIEW_PLUGIN"]
LoadPlugin(plugin, remote=False, ns=globals())
out = os.environ.get("RBF_TEST_OUTPUT_DIR", ".")
failures = []


def cells(proxy):
    proxy.UpdatePipeline()
    return proxy.GetDataInformation().GetNumberOfCells()


def expect_empty(what, proxy, message):
    n = cells(proxy)
    print("EXPECT: %s" % message)
    if n != 0:
        failures.append("%s: output has %d cells" % (what, n))
    print("%s: output has %d cells" % (what, n))


wavelet = Wavelet()
wavelet.WholeExtent = [0, 7, 0, 7, 0, 7]
vectors = Calculator(Input=wavelet)
vectors.ResultArrayName = "vec"
vectors.Function = "RTData*iHat + 2*RTData*jHat + 3*RTData*kHat"
fit = RBFOctreeFit(Input=vectors)
fit.Scalars = ["POINTS", "vec"]
fit.Component = 3
expect_empty("component 3 of a 3-component array", fit, "component 3 requested")
Delete(fit)

empty = ProgrammableSource()
empty.OutputDataSetType = "vtkImageData"
empty.Script = "pass"
fit = RBFOctreeFit(Input=empty)
expect_empty("empty image", fit, "empty")
Delete(fit)

nan = ProgrammableSource()
nan.OutputDataSetType = "vtkImageData"
nan.ScriptRequestInformation = """
executive = self.GetExecutive()
executive.GetOutputInformation(0).Set(executive.WHOLE_EXTENT(), 0, 7, 0, 7, 0, 7)
"""
nan.Script = """
import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk
out = self.GetOutput()
out.SetExtent(0, 7, 0, 7, 0, 7)
a = np.linspace(0.0, 1.0, 512).astype(np.float32)
a[100] = np.nan
v = numpy_to_vtk(a, deep=1)
v.SetName("withnan")
out.GetPointData().SetScalars(v)
"""
fit = RBFOctreeFit(Input=nan)
fit.Scalars = ["POINTS", "withnan"]
expect_empty("NaN samples", fit, "NaN")
Delete(fit)

for name, data in (("random.rbf", os.urandom(3000)), ("text.rbf", b"not an octree\n" * 40),
                   ("empty.rbf", b"")):
    path = os.path.join(out, "pv-" + name)
    with open(path, "wb") as f:
        f.write(data)
    r = RBFOctreeReader(FileName=path)
    expect_empty(name, r, "Cannot read an RBF octree")
    Delete(r)

# A valid octree, truncated.
good = RBFOctreeFit(Input=wavelet)
good.Scalars = ["POINTS", "RTData"]
n_good = cells(good)
if n_good < 1:
    failures.append("a valid fit after the failures gave no octree")
path = os.path.join(out, "pv-good.rbf")
SaveData(path, proxy=good)
data = open(path, "rb").read()
cut = os.path.join(out, "pv-truncated.rbf")
with open(cut, "wb") as f:
    f.write(data[: len(data) // 2])
r = RBFOctreeReader(FileName=cut)
expect_empty("truncated .rbf", r, "truncated")
Delete(r)
r = RBFOctreeReader(FileName=path)
if cells(r) != n_good:
    failures.append("the valid file did not read back")

# The representation of a grid that is not an RBF octree: a message, not a crash.
htg = HyperTreeGrid()
view = CreateView("RenderView")
rep = Show(htg, view)
if "RBF Volume" in rep.GetProperty("Representation").Available:
    rep.SetRepresentationType("RBF Volume")
    Render(view)
    print("EXPECT: not an RBF octree")

if failures:
    print("FAIL: " + "; ".join(failures))
    sys.exit(1)
print("DONE")
