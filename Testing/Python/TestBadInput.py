"""Bad input from Python gives an error message (ErrorEvent with text), an empty output and
no crash: a corrupt / truncated / empty / missing .rbf, an empty image, a non-numeric
(string) array, a component that does not exist, NaN samples. A valid fit still works after
the failures (no state is left broken).
"""
import os

import rbftesting as t

from vtkmodules.vtkCommonCore import VTK_STRING, vtkCommand, vtkFloatArray, vtkStringArray
from vtkmodules.vtkCommonDataModel import vtkDataObject, vtkImageData

import rbfvolume

out = t.output_dir()


class Errors:
    """Collects the messages of ErrorEvent (vtkErrorMacro) raised by an algorithm."""

    CallDataType = VTK_STRING  # the message arrives as calldata

    def __init__(self, alg):
        self.messages = []
        alg.AddObserver(vtkCommand.ErrorEvent, self)

    def __call__(self, caller, event, calldata=None):
        # "ERROR: In file, line N\nvtkClass (0x...): message": keep the message line.
        text = str(calldata) if calldata is not None else event
        self.messages.append(text.strip().splitlines()[-1] if text.strip() else text)

    def text(self):
        return " | ".join(self.messages)


def expect_error(alg, what, words=()):
    errs = Errors(alg)
    alg.Update()
    msg = errs.text()
    t.check(len(errs.messages) > 0, "%s: an error is reported (%s)" % (what, msg[:200]))
    for w in words:
        t.check(w.lower() in msg.lower(), "%s: the message mentions '%s'" % (what, w))
    data = alg.GetOutputDataObject(0)
    n = t.cell_count(data)
    t.check(n == 0, "%s: the output is empty (%d cells)" % (what, n))


def write_bytes(name, data):
    p = os.path.join(out, name)
    with open(p, "wb") as f:
        f.write(data)
    return p


def reader_for(path):
    r = rbfvolume.vtkRBFOctreeReader()
    r.SetFileName(path)
    return r


# ---- .rbf files ---------------------------------------------------------------------------
expect_error(reader_for(os.path.join(out, "does-not-exist.rbf")), "missing file")
expect_error(reader_for(write_bytes("empty.rbf", b"")), "empty file")
expect_error(reader_for(write_bytes("garbage.rbf", os.urandom(4096))), "random bytes")
expect_error(reader_for(write_bytes("text.rbf", b"this is not an octree\n" * 50)), "text file")
t.check(rbfvolume.vtkRBFOctreeReader.CanReadFile(os.path.join(out, "garbage.rbf")) == 0,
        "CanReadFile rejects random bytes")


def image(dims, values=None, name="f", array=None):
    img = vtkImageData()
    img.SetDimensions(*dims)
    if array is None:
        array = vtkFloatArray()
        array.SetName(name)
        n = dims[0] * dims[1] * dims[2]
        array.SetNumberOfTuples(n)
        for i in range(n):
            array.SetValue(i, values(i) if values else float(i % 7))
    img.GetPointData().AddArray(array)
    img.GetPointData().SetActiveScalars(array.GetName())
    return img


def fitter_for(img, name="f"):
    f = rbfvolume.vtkRBFOctreeFitter()
    f.SetInputData(img)
    f.SetInputArrayToProcess(0, 0, 0, vtkDataObject.FIELD_ASSOCIATION_POINTS, name)
    return f


# ---- images -------------------------------------------------------------------------------
expect_error(fitter_for(vtkImageData()), "empty image")
strings = vtkStringArray()
strings.SetName("s")
strings.SetNumberOfValues(8 * 8 * 8)
for i in range(8 * 8 * 8):
    strings.SetValue(i, "x")
img_s = image((8, 8, 8), array=strings)
expect_error(fitter_for(img_s, "s"), "string array")
expect_error(fitter_for(image((8, 8, 8)), "no-such-array"), "missing array")
vec = vtkFloatArray()
vec.SetName("v")
vec.SetNumberOfComponents(3)
vec.SetNumberOfTuples(8 * 8 * 8)
for i in range(8 * 8 * 8):
    vec.SetTuple3(i, i, 2 * i, 3 * i)
f_vec = fitter_for(image((8, 8, 8), array=vec), "v")
if hasattr(f_vec, "SetComponent"):
    f_vec.SetComponent(3)
    expect_error(f_vec, "component 3 of a 3-component array")
else:
    expect_error(f_vec, "3-component array without a component choice")
expect_error(fitter_for(image((8, 8, 8), values=lambda i: float("nan") if i == 100 else 1.0)),
             "NaN sample", words=["nan"])

# ---- a valid fit afterwards ---------------------------------------------------------------
ok = fitter_for(image((9, 8, 7), values=lambda i: float(i % 11)))
errs = Errors(ok)
ok.Update()
t.check(not errs.messages and t.cell_count(ok.GetOutput()) >= 1,
        "a valid fit still works after the failures (%d RBFs)" % t.cell_count(ok.GetOutput()))

# ---- abort from a progress observer: no partial output, and the next run works ------------
big = fitter_for(image((40, 40, 40), values=lambda i: float((i * 7919) % 101)))
state = {"calls": 0}


def abort_soon(caller, _event):
    state["calls"] += 1
    if caller.GetProgress() > 0.0:
        caller.SetAbortExecute(1)


tag = big.AddObserver(vtkCommand.ProgressEvent, abort_soon)
big.Update()
t.check(state["calls"] >= 1, "the fit reports progress (%d events)" % state["calls"])
t.check(t.cell_count(big.GetOutput()) == 0, "an aborted fit leaves an empty output")
big.RemoveObserver(tag)
big.SetAbortExecute(0)
big.Modified()
big.Update()
t.check(t.cell_count(big.GetOutput()) >= 1, "the same filter fits after the abort (%d RBFs)"
        % t.cell_count(big.GetOutput()))

# ---- a truncated copy of a valid file -----------------------------------------------------
good = os.path.join(out, "good.rbf")
w = rbfvolume.vtkRBFOctreeWriter()
w.SetInputConnection(ok.GetOutputPort())
w.SetFileName(good)
t.check(w.Write() == 1, "the valid octree is written")
data = open(good, "rb").read()
expect_error(reader_for(write_bytes("truncated.rbf", data[: len(data) - 17])), "truncated file")
flipped = bytearray(data)
flipped[len(flipped) // 2] ^= 0x5A
expect_error(reader_for(write_bytes("flipped.rbf", bytes(flipped))), "one flipped byte")
r = reader_for(good)
errs = Errors(r)
r.Update()
t.check(not errs.messages and t.cell_count(r.GetOutput()) == t.cell_count(ok.GetOutput()),
        "the untouched file reads back")
# Writing to a folder that does not exist fails cleanly and leaves nothing behind.
w2 = rbfvolume.vtkRBFOctreeWriter()
w2.SetInputConnection(ok.GetOutputPort())
bad_path = os.path.join(out, "no-such-dir", "x.rbf")
errs = Errors(w2)
w2.SetFileName(bad_path)
t.check(w2.Write() == 0 or errs.messages, "writing into a missing folder reports failure")
t.check(not os.path.exists(bad_path), "and leaves no file")
print("DONE")
