"""The README's examples run as documented: Examples/Python/fit_and_render.py with
/usr/bin/python3 and, when ParaView is there, Examples/ParaView/fit_and_render_pv.py with
pvbatch, on a generated volume; each must write a readable .rbf and a
PNG showing the volume.

  TestExample.py python            (argv[1]: which example; argv[2]: pvbatch for "paraview")
"""
import os
import subprocess
import sys

import rbftesting as t

which = sys.argv[1]
src = os.environ["RBF_SOURCE_DIR"]
out = t.output_dir()

# A generated volume: small enough for the test to be quick (the examples' own default,
# a 2 % global-RMS fit, runs several complete fits), and there in any checkout.
if True:
    from vtkmodules.vtkImagingCore import vtkRTAnalyticSource
    from vtkmodules.vtkIOXML import vtkXMLImageDataWriter
    s = vtkRTAnalyticSource()
    s.SetWholeExtent(-16, 15, -16, 15, -16, 15)
    w = vtkXMLImageDataWriter()
    w.SetInputConnection(s.GetOutputPort())
    vti = os.path.join(out, "example-input.vti")
    w.SetFileName(vti)
    w.Write()

rbf = os.path.join(out, "example-%s.rbf" % which)
png = os.path.join(out, "example-%s.png" % which)
for p in (rbf, png):
    if os.path.exists(p):
        os.remove(p)
if which == "python":
    cmd = [sys.executable, os.path.join(src, "Examples", "Python", "fit_and_render.py"), vti, rbf,
           png, "--size", "256", "256"]
else:
    cmd = [sys.argv[2], os.path.join(src, "Examples", "ParaView", "fit_and_render_pv.py"),
           os.environ["RBF_PARAVIEW_PLUGIN"], vti, rbf, png]
print(" ".join(cmd))
r = subprocess.run(cmd, timeout=400)
t.check(r.returncode == 0, "the example exits with 0")
t.check(os.path.exists(rbf) and os.path.getsize(rbf) > 512, "it wrote %s" % rbf)
t.check(os.path.exists(png), "it wrote %s" % png)

import rbfvolume  # noqa: E402
reader = rbfvolume.vtkRBFOctreeReader()
reader.SetFileName(rbf)
reader.Update()
n = t.cell_count(reader.GetOutput())
t.check(n >= 1, "the .rbf reads back (%d RBFs)" % n)
img = t.read_png(png)
bg = img[0, 0, :3]
ok, frac = t.not_blank(img, bg)
t.check(ok, "the PNG shows the volume (%.1f %% of pixels differ from the background)" % (100 * frac))
t.check(t.colour_spread(img) >= 20, "the PNG is colour mapped (%d colours)" % t.colour_spread(img))
