# SPDX-License-Identifier: BSD-3-Clause
"""vtkFixedPointVolumeRayCastMapper of the VTK this Python imports (CpuAnchors.py runs it with
the PyPI wheel's) on the scenes RenderBenchmark --anchor-out wrote: the same raw volume,
camera, sample distance, transfer functions and shading as the system VTK's frames.

    python wheel_fixedpoint.py SCENES_DIR FRAMES THREADS

Prints "wheel <backend> <dataset> <style> <blend> <median ms>" per scene and vtkSMPTools
backend: the wheel's default (Sequential: one thread) and STDThread with THREADS threads.
"""
import sys
import time

from vtkmodules.vtkCommonCore import vtkSMPTools, vtkVersion
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderer,
                                         vtkRenderWindow, vtkVolume, vtkVolumeProperty)
from vtkmodules.vtkRenderingVolume import vtkFixedPointVolumeRayCastMapper
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 (the render window's implementation)
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401 (the ray-cast image display helper)


def parse(line):
    t = line.split()
    s = {"name": t[1], "style": t[2], "blend": int(t[3]), "sd": float(t[5]),
         "unit": float(t[6])}
    i = t.index("shade")
    s["shade"] = int(t[i + 1])
    s["light"] = [float(x) for x in t[i + 2:i + 6]]
    i = t.index("camera")
    s["camera"] = [float(x) for x in t[i + 1:i + 13]]
    i = t.index("size")
    s["size"] = (int(t[i + 1]), int(t[i + 2]))
    s["o"], s["c"] = [], []
    k = i + 3
    while k < len(t):
        if t[k] == "o":
            s["o"].append((float(t[k + 1]), float(t[k + 2])))
            k += 3
        else:
            s["c"].append(tuple(float(x) for x in t[k + 1:k + 5]))
            k += 5
    return s


def main():
    folder, frames, threads = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    print(f"# wheel: VTK {vtkVersion.GetVTKVersion()}, default vtkSMPTools backend "
          f"{vtkSMPTools.GetBackend()}")
    volumes = {}
    for line in open(f"{folder}/scenes.txt"):
        if not line.startswith("scene "):
            continue
        s = parse(line)
        if s["name"] not in volumes:
            r = vtkXMLImageDataReader()
            r.SetFileName(f"{folder}/{s['name']}.vti")
            r.Update()
            volumes[s["name"]] = r.GetOutput()
        otf = vtkPiecewiseFunction()
        for x, a in s["o"]:
            otf.AddPoint(x, a)
        ctf = vtkColorTransferFunction()
        for x, r_, g, b in s["c"]:
            ctf.AddRGBPoint(x, r_, g, b)
        prop = vtkVolumeProperty()
        prop.SetScalarOpacity(otf)
        prop.SetColor(ctf)
        prop.SetScalarOpacityUnitDistance(s["unit"])
        prop.SetInterpolationTypeToLinear()
        prop.SetShade(s["shade"])
        prop.SetAmbient(s["light"][0])
        prop.SetDiffuse(s["light"][1])
        prop.SetSpecular(s["light"][2])
        prop.SetSpecularPower(s["light"][3])
        mapper = vtkFixedPointVolumeRayCastMapper()
        mapper.SetInputData(volumes[s["name"]])
        mapper.SetAutoAdjustSampleDistances(0)
        mapper.SetSampleDistance(s["sd"])
        mapper.SetImageSampleDistance(1.0)
        vol = vtkVolume()
        vol.SetMapper(mapper)
        vol.SetProperty(prop)
        ren = vtkRenderer()
        ren.SetBackground(0, 0, 0)
        ren.AddVolume(vol)
        win = vtkRenderWindow()
        win.SetSize(*s["size"])
        win.SetMultiSamples(0)
        win.AddRenderer(ren)
        c = s["camera"]
        cam = ren.GetActiveCamera()
        cam.SetPosition(c[0:3])
        cam.SetFocalPoint(c[3:6])
        cam.SetViewUp(c[6:9])
        cam.SetViewAngle(c[9])
        ren.ResetCameraClippingRange()
        for backend in ("Sequential", "STDThread"):
            if not vtkSMPTools.SetBackend(backend):
                continue
            vtkSMPTools.Initialize(threads if backend != "Sequential" else 1)
            mapper.Modified()
            win.Render()  # warm-up
            t = []
            for _ in range(frames):
                t0 = time.perf_counter()
                win.Render()
                t.append(1000.0 * (time.perf_counter() - t0))
            t.sort()
            print(f"wheel {backend} {s['name']} {s['style']} {s['blend']} {t[len(t) // 2]:.1f} "
                  f"({vtkSMPTools.GetEstimatedNumberOfThreads()} threads)")
            sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
