"""The expat workaround applies itself: without LD_PRELOAD, with VTK's XML modules imported
before rbfvolume, a .vti with raw appended data (Data/headsq.vti) reads after
``import rbfvolume``; the hint for a failed read names the cause and the preload.
Skips where the build needs no workaround (VTK >= 9.3 or no expat headers).
"""
import os

from vtkmodules.vtkIOXML import vtkXMLImageDataReader

import rbftesting as t

t.check("LD_PRELOAD" not in os.environ or "expat" not in os.environ["LD_PRELOAD"],
        "runs without the preload")
import rbfvolume  # noqa: E402

if not rbfvolume._EXPAT_FIX_NAME:
    t.skip("this build needs no expat workaround")
t.check(rbfvolume.EXPAT_FIX is not None and os.path.isfile(rbfvolume.EXPAT_FIX),
        "the package finds %s" % rbfvolume.EXPAT_FIX)
t.check(rbfvolume.EXPAT_FIX_ACTIVE, "importing rbfvolume applied the workaround")
reader = vtkXMLImageDataReader()
reader.SetFileName(os.path.join(os.environ["RBF_TEST_DATA_DIR"], "headsq.vti"))
reader.Update()
n = reader.GetOutput().GetNumberOfPoints()
t.check(n == 256 * 256 * 93 or n > 0, "headsq.vti reads (%d points)" % n)
hint = rbfvolume.xml_read_hint("x.vti")
t.check("LD_PRELOAD=" + rbfvolume.EXPAT_FIX in hint and "19258" in hint,
        "the hint names the cause and the fix: " + hint)
