"""The rbfvolume package imports beside vtkmodules, exposes every VTK class of the project,
mixes with VTK's own classes, and hides the methods that take rbf:: (non-VTK) types.

argv[1:]: the class names the build found in Filters/ and Rendering/ (vtk*.h with a .cxx).
"""
import sys

import rbftesting as t

import vtkmodules.vtkCommonCore as vcc
import vtkmodules.vtkCommonDataModel as vdm

import rbfvolume

expected = sys.argv[1:]
t.check(len(expected) > 0, "the build lists %d wrapped classes" % len(expected))
for name in expected:
    t.check(hasattr(rbfvolume, name), "rbfvolume.%s exists" % name)
    cls = getattr(rbfvolume, name)
    obj = cls()
    t.check(obj.IsA("vtkObject") and obj.GetClassName() == name,
            "%s() is a vtkObject named %s" % (name, obj.GetClassName()))
    # PrintSelf runs through the wrapped object without crashing and names the class.
    t.check(name in str(obj), "%s prints itself" % name)
    # Methods taking rbf:: types are compiled out for the wrappers (#ifndef __VTK_WRAP__).
    for hidden in ("ToHyperTreeGrid", "FromHyperTreeGrid", "InfoToFieldData",
                   "InfoFromFieldData", "GetOctree", "SetOctree"):
        if hidden in dir(cls):
            t.fail("%s.%s takes rbf:: types but is visible to Python" % (name, hidden))
t.check(set(expected) <= set(rbfvolume.__all__), "__all__ lists every class")

# The wrapped classes are the same VTK as vtkmodules: VTK's own HTG is accepted by them.
if "vtkRBFOctreeConverter" in expected:
    htg = vdm.vtkHyperTreeGrid()
    t.check(rbfvolume.vtkRBFOctreeConverter.IsRBFOctree(htg) is False,
            "an empty vtkHyperTreeGrid from vtkmodules is not an RBF octree")
if "vtkRBFOctreeFitter" in expected:
    f = rbfvolume.vtkRBFOctreeFitter()
    t.check(f.IsA("vtkAlgorithm"), "the fitter is a vtkAlgorithm")
if "vtkRBFVolumeMapper" in expected:
    m = rbfvolume.vtkRBFVolumeMapper()
    t.check(m.IsA("vtkVolumeMapper"), "the mapper is a vtkVolumeMapper")
print("VTK %s, rbfvolume %s, python %s" % (vcc.vtkVersion.GetVTKVersion(), rbfvolume.__version__,
                                           sys.version.split()[0]))
