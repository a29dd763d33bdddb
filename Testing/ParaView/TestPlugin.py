"""ParaView plugin test, one script for pvpython, pvbatch and a pvpython client of pvserver.

  pvpython --force-offscreen-rendering TestPlugin.py builtin <tag>
  pvbatch TestPlugin.py builtin <tag>
  pvpython TestPlugin.py client <tag> <port>     (TestClientServer.py starts the server)

For a Wavelet source and the bundled CT volume (Data/headsq.vti): load the plugin, apply
"RBF Octree Fit", check the octree's Information (field data: RBF count, levels, errors,
bytes), switch to the "RBF Volume" representation, set a colour map and an opacity ramp,
save a screenshot and check it (not blank, many colours, close to the baseline) against an
independent truth: ParaView's own "Volume" representation of the original image with the
same colour map, opacity and camera. Then save the octree with the plugin's writer, read it
back with its reader (File > Open path: OpenDataFile) and check the count and MaximumLevel.
"""
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "Python"))
import rbftesting as t  # noqa: E402

from paraview.simple import *  # noqa: E402,F401,F403
from paraview import servermanager as sm  # noqa: E402

mode = sys.argv[1] if len(sys.argv) > 1 else "builtin"
tag = sys.argv[2] if len(sys.argv) > 2 else mode
plugin = os.environ.get("RBF_PARAVIEW_PLUGIN", "")
t.check(os.path.exists(plugin), "plugin file %s exists" % plugin)

if mode == "client":
    port = int(sys.argv[3])
    Connect("127.0.0.1", port)
    t.check(sm.ActiveConnection.IsRemote(), "connected to pvserver on 127.0.0.1:%d" % port)
    # The server runs the filters and the mapper; the client needs the proxy definitions.
    LoadPlugin(plugin, remote=True, ns=globals())
LoadPlugin(plugin, remote=False, ns=globals())
t.check("RBFOctreeFit" in globals(), "the plugin adds the RBF Octree Fit filter")

out = t.output_dir()
W, H = 256, 256
BACKGROUND = [0.32, 0.34, 0.43]


def field(proxy, name):
    arr = proxy.FieldData[name]
    return arr.GetRange(0)[0] if arr is not None else None


def setup_view():
    view = CreateView("RenderView")
    view.ViewSize = [W, H]
    view.OrientationAxesVisibility = 0
    view.Background = BACKGROUND
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    return view


def colour_and_opacity(name, lo, hi):
    lut = GetColorTransferFunction(name)
    lut.ApplyPreset("Cool to Warm", True)
    lut.RescaleTransferFunction(lo, hi)
    pwf = GetOpacityTransferFunction(name)
    # Transparent low values, a ramp to 0.6 at the top: shows inner structure.
    pwf.Points = [lo, 0.0, 0.5, 0.0, lo + 0.35 * (hi - lo), 0.0, 0.5, 0.0, hi, 0.6, 0.5, 0.0]
    pwf.RescaleTransferFunction(lo, hi)
    return lut, pwf


def same_camera(view, bounds):
    view.CameraFocalPoint = [(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2,
                             (bounds[4] + bounds[5]) / 2]
    d = max(bounds[1] - bounds[0], bounds[3] - bounds[2], bounds[5] - bounds[4])
    fp = view.CameraFocalPoint
    view.CameraPosition = [fp[0] + 1.2 * d, fp[1] - 1.6 * d, fp[2] + 1.0 * d]
    view.CameraViewUp = [0, 0, 1]
    view.CameraViewAngle = 30
    view.CameraParallelProjection = 0


def scene(name, image_source, array, fit_properties):
    print("---- scene %s (%s) ----" % (name, tag))
    fit = RBFOctreeFit(Input=image_source)
    fit.Scalars = ["POINTS", array]
    for k, v in fit_properties.items():
        setattr(fit, k, v)
    t0 = time.time()
    fit.UpdatePipeline()
    print("%s: fit in %.1f s" % (name, time.time() - t0))

    # Information panel: the octree's field data.
    info = fit.GetDataInformation()
    t.check(info.GetDataSetTypeAsString() == "vtkHyperTreeGrid",
            "%s: the fit produces a vtkHyperTreeGrid" % name)
    count = field(fit, "RBFCount")
    nbytes = field(fit, "RBFNodeBytes")
    levels = field(fit, "RBFLevels")
    rms = field(fit, "RBFRMSPercent")
    vmax_err = field(fit, "RBFMaxPercent")
    print("%s: RBFs %s, levels %s, RMS %s %%, max %s %%, bytes %s"
          % (name, count, levels, rms, vmax_err, nbytes))
    t.check(count is not None and count >= 1, "%s: Information shows RBFCount" % name)
    t.check(nbytes == 32 * count, "%s: Information shows RBFNodeBytes = 32 x RBFCount" % name)
    # Render memory: the nodes and the mapper's skip grid at its default depth 6 (or log2N - 1
    # if coarser): 2 bytes a cell over the grids 1..d, (8^(d+1) - 8) / 7 cells, or where that
    # exceeds the default Skip Grid Budget (0.075 of the node bytes) the sparse form, at most
    # the budget or its fixed part (the dense depths below d - 2 and the sparse depths'
    # indexes), whichever is larger. A fit in compact nodes (a file of version 2, not
    # 512 + 32 bytes a node) renders from 12-byte nodes, 16 bytes of child ranks per 64 nodes
    # and a decode table of 64 + 2 x levels floats.
    log2n = field(fit, "RBFLog2N")
    d = min(6, int(log2n) - 1)
    cells = lambda k: (8 ** k - 8) // 7  # skipGridOffset
    dense = 2 * cells(d + 1) if d >= 1 else 0
    compact = field(fit, "RBFFileBytes") != 512 + 32 * count
    node_mem = (12 * count + 16 * ((int(count) + 63) // 64) + 4 * (64 + 2 * levels)
                if compact else nbytes)
    budget = int(0.075 * node_mem)
    grid = field(fit, "RBFSkipGridBytes")
    rmem = field(fit, "RBFRenderMemoryBytes")
    print("%s: render memory %s bytes (skip grid %s, dense %d, budget %d)"
          % (name, rmem, grid, dense, budget))
    if dense <= budget or d < 2:
        t.check(grid == dense,
                "%s: Information shows RBFSkipGridBytes = the depth-%d grid's %d bytes" % (name, d, dense))
    else:
        low = max(1, d - 3)
        fixed = 2 * (cells(low + 1) + 2 * (d - low) +
                     sum(6 * ((8 ** (k - 1) + 31) // 32) for k in range(low + 1, d + 1)))
        t.check(0 < grid <= max(budget, fixed) and grid < dense,
                "%s: Information shows RBFSkipGridBytes = a sparse depth-%d grid within %d bytes"
                % (name, d, max(budget, fixed)))
    t.check(rmem == node_mem + grid,
            "%s: Information shows RBFRenderMemoryBytes = %s nodes + skip grid"
            % (name, "compact" if compact else "32-byte"))
    t.check(levels is not None and levels >= 1, "%s: Information shows RBFLevels" % name)
    t.check(rms is not None and 0 <= rms < 100, "%s: Information shows the RMS error" % name)
    t.check(vmax_err is not None and vmax_err >= rms, "%s: Information shows the max error" % name)
    t.check(info.GetNumberOfCells() == count, "%s: one HTG cell per RBF" % name)

    lo, hi = image_source.PointData[array].GetRange(0)

    # Truth: ParaView's own volume rendering of the original image.
    view = setup_view()
    SetActiveView(view)
    raw = Show(image_source, view)
    raw.SetRepresentationType("Volume")
    ColorBy(raw, ("POINTS", array))
    colour_and_opacity(array, lo, hi)
    bounds = image_source.GetDataInformation().GetBounds()
    same_camera(view, bounds)
    Render(view)
    truth_png = os.path.join(out, "%s-%s-truth.png" % (name, tag))
    SaveScreenshot(truth_png, view, ImageResolution=[W, H])
    Hide(image_source, view)

    rep = Show(fit, view)
    types = rep.GetProperty("Representation").Available
    t.check("RBF Volume" in types, "%s: 'RBF Volume' is in the representation menu" % name)
    rep.SetRepresentationType("RBF Volume")
    # The colour map is the one ParaView's editors drive; the array only names it (the
    # reconstructed function is mapped), so colour by an octree array but share the image's.
    ColorBy(rep, ("CELLS", "Maximum"))
    rep.LookupTable = GetColorTransferFunction(array)
    rep.ScalarOpacityFunction = GetOpacityTransferFunction(array)
    rep.RBFReconstructionBlend = 8
    # Same opacity per unit length as ParaView's Volume representation chose for the image.
    rep.ScalarOpacityUnitDistance = raw.ScalarOpacityUnitDistance
    t0 = time.time()
    Render(view)
    print("%s: first RBF Volume render in %.1f s" % (name, time.time() - t0))
    png = os.path.join(out, "%s-%s.png" % (name, tag))
    SaveScreenshot(png, view, ImageResolution=[W, H])
    rep.UpdatePropertyInformation()
    used = rep.GetProperty("RBFBackendUsed").GetData()
    print("%s: drawn by the %s backend" % (name, used or "server's"))
    if mode != "client":
        # (In client-server mode the client's copy of the representation never renders:
        # the server does, and the picture checks below are what show it.)
        t.check(used in ("CPU", "CUDA"), "%s: the RBF mapper drew the frame" % name)

    img = t.read_png(png)
    truth = t.read_png(truth_png)
    ok, frac = t.not_blank(img, BACKGROUND)
    t.check(ok, "%s: screenshot not blank (%.1f%% of pixels are volume)" % (name, 100 * frac))
    ok_truth, frac_truth = t.not_blank(truth, BACKGROUND)
    t.check(ok_truth, "%s: truth screenshot not blank (%.1f%%)" % (name, 100 * frac_truth))
    spread = t.colour_spread(img)
    t.check(spread >= 30, "%s: %d distinct colours (a colour map, not a flat fill)" % (name, spread))
    p = t.psnr(img, truth)
    print("%s: PSNR of RBF Volume vs ParaView Volume of the input: %.2f dB" % (name, p))
    t.check(p >= 22.0, "%s: RBF Volume matches ParaView's Volume of the input (PSNR %.1f dB >= 22)"
            % (name, p))
    pf, n = t.psnr_foreground(img, truth, BACKGROUND)
    print("%s: PSNR over the %d pixels showing the volume: %.2f dB" % (name, n, pf))
    t.check(pf >= 18.0, "%s: foreground PSNR %.1f dB >= 18" % (name, pf))
    t.compare_baseline(png, "ParaView-%s.png" % name, 0.03)

    # The skip grid's budget never changes the picture (0: always the dense grid).
    prop = lambda p: rep.GetProperty(p).GetData()
    t.check(abs(prop("RBFSkipGridBudget") - 0.075) < 1e-12 and prop("RBFSkipGridDepth") == 6
            and prop("RBFCompactDeviceNodes") == 0,
            "%s: Skip Grid Budget 0.075, Skip Grid Depth 6, Compact Device Nodes off" % name)
    rep.RBFSkipGridBudget = 0.0
    Render(view)
    dense_png = os.path.join(out, "%s-%s-dense-grid.png" % (name, tag))
    SaveScreenshot(dense_png, view, ImageResolution=[W, H])
    t.check(t.rmse(t.read_png(dense_png), img) == 0.0, "%s: Skip Grid Budget 0 gives the same image" % name)
    rep.RBFSkipGridBudget = 0.075

    # Shading and MIP change the picture (the properties reach the mapper).
    rep.Shade = 1
    Render(view)
    shaded_png = os.path.join(out, "%s-%s-shaded.png" % (name, tag))
    SaveScreenshot(shaded_png, view, ImageResolution=[W, H])
    t.check(t.rmse(t.read_png(shaded_png), img) > 0.002, "%s: Shade changes the image" % name)
    rep.Shade = 0
    rep.BlendMode = "Maximum Intensity"
    Render(view)
    mip_png = os.path.join(out, "%s-%s-mip.png" % (name, tag))
    SaveScreenshot(mip_png, view, ImageResolution=[W, H])
    t.check(t.rmse(t.read_png(mip_png), img) > 0.01, "%s: the MIP blend mode changes the image" % name)
    rep.BlendMode = "Composite"
    # Gradient opacity reaches the mapper: a function that thins out low-gradient samples
    # changes the picture while UseGradientOpacity is on, and nothing while it is off.
    g = 0.25 * (hi - lo)
    rep.GradientOpacityFunction = CreatePiecewiseFunction(Points=[0, 0, 0.5, 0, g, 1, 0.5, 0])
    Render(view)
    go_off_png = os.path.join(out, "%s-%s-go-off.png" % (name, tag))
    SaveScreenshot(go_off_png, view, ImageResolution=[W, H])
    e_off = t.rmse(t.read_png(go_off_png), img)
    t.check(e_off < 1e-6, "%s: a gradient opacity function that is not in use changes nothing "
            "(RMSE %.2e)" % (name, e_off))
    rep.UseGradientOpacity = 1
    Render(view)
    go_png = os.path.join(out, "%s-%s-go.png" % (name, tag))
    SaveScreenshot(go_png, view, ImageResolution=[W, H])
    e_go = t.rmse(t.read_png(go_png), img)
    t.check(e_go > 0.005, "%s: UseGradientOpacity changes the image (RMSE %.4f)" % (name, e_go))
    rep.UseGradientOpacity = 0
    # The mapper's own properties reach it: the root level alone is a blob, not the volume.
    rep.RBFMaximumLevel = 0
    Render(view)
    coarse_png = os.path.join(out, "%s-%s-level0.png" % (name, tag))
    SaveScreenshot(coarse_png, view, ImageResolution=[W, H])
    t.check(t.rmse(t.read_png(coarse_png), img) > 0.01, "%s: RBFMaximumLevel 0 changes the image" % name)
    rep.RBFMaximumLevel = -1
    rep.RBFReconstructionBlend = 1
    Render(view)
    b1_png = os.path.join(out, "%s-%s-blend1.png" % (name, tag))
    SaveScreenshot(b1_png, view, ImageResolution=[W, H])
    e1 = t.rmse(t.read_png(b1_png), img)
    t.check(0.0 < e1 < 0.1, "%s: 1-sample blending differs, not much, from 8 (RMSE %.4f)" % (name, e1))
    rep.RBFReconstructionBlend = 8

    # Writer (File > Save Data) and reader (File > Open) through the plugin.
    rbf_file = os.path.join(out, "%s-%s.rbf" % (name, tag))
    if os.path.exists(rbf_file):
        os.remove(rbf_file)
    SaveData(rbf_file, proxy=fit)
    if mode != "client":
        t.check(os.path.exists(rbf_file) and
                os.path.getsize(rbf_file) == field(fit, "RBFFileBytes"),
                "%s: SaveData wrote %s" % (name, rbf_file))
    reader = OpenDataFile(rbf_file)
    t.check(reader is not None and reader.GetXMLName() == "RBFOctreeReader",
            "%s: OpenDataFile picks the plugin's .rbf reader" % name)
    reader.UpdatePipeline()
    t.check(field(reader, "RBFCount") == count, "%s: the file reads back with %d RBFs" % (name, count))
    if levels > 1:
        reader.MaximumLevel = 1
        reader.UpdatePipeline()
        fewer = reader.GetDataInformation().GetNumberOfCells()
        t.check(1 <= fewer < count, "%s: MaximumLevel 1 reads a coarser prefix (%d < %d nodes)"
                % (name, fewer, count))
    Delete(reader)
    Delete(rep)
    Delete(fit)
    Delete(view)


wavelet = Wavelet()
wavelet.WholeExtent = [-15, 16, -15, 16, -15, 16]
wavelet.UpdatePipeline()
scene("Wavelet", wavelet, "RTData", {})

ct = t.data_file("headsq.vti")
if ct:
    reader = XMLImageDataReader(FileName=[ct])
    reader.UpdatePipeline()
    arr = reader.PointData.keys()[0]
    scene("headsq", reader, arr, {})
else:
    print("note: Data/headsq.vti is not in this checkout; the CT scene is skipped")
print("DONE")
