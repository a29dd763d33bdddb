"""MPI benchmark of RBF Octree Fit and the RBF Volume representation under pvbatch.

  python3 Benchmarks/MPIBenchmark.py --plugin build/lib/paraview-5.11/plugins/RBFVolume/RBFVolume.so
      [--size 512] [--ranks "1 2 4"] [--node-rms 2.5] [--image 1024] [--frames 3]
      [--project 64] [--mpirun mpirun] [--pvbatch pvbatch] [--scratch DIR] [--report]

Run under a display (xvfb-run -a -s "-screen 0 1280x1024x24 -noreset"). For each N in
--ranks it runs `mpirun -np N [--oversubscribe] pvbatch MPIBenchmark.py --job ...` with one
OpenMP thread per rank (OMP_NUM_THREADS=1) and OpenMPI's run-as-root variables: the volume is
ParaView's Wavelet (vtkRTAnalyticSource, centred) of --size^3 float samples, deterministic and
generated per piece (every rank makes only its piece and ghosts); RBF Octree Fit at node RMS
--node-rms % of the value range (the range reduced over the ranks); shown as RBF Volume at
--image^2, coloured by RTData, with ordered compositing (ParaView's IceT). Per rank:
  fit s       ParaView's timer log (vtkPVTimerInformation gathered from every rank),
              "Execute RBFOctreeFit1": the filter's RequestData on that rank, wall clock;
  fit CPU s   the rank's user + system CPU seconds across the fit (getrusage before and after;
              with one thread per rank this is the fit's work, whatever else loads the machine);
  render s    the timer log's ICET_RENDER_TIME, the rank's local frame (ray casting and drawing
              its image; one rank: the still render), median over --frames frames after one
              warm-up frame;
  composite s the timer log's ICET_COMPOSITE_TIME (median; includes waiting for slower ranks);
              the summary derives compositing as the frame's wall time on rank 0 minus the
              slowest rank's render time;
  CPU s per frame  over the timed frames (includes MPI's busy waiting);
  peak RSS    getrusage ru_maxrss after the fit and after the frames (a Programmable Filter on
              every rank reads it; servermanager.Fetch gathers them).

--project P (0: skip) fits the same volume as P pieces one after another in one process (one
thread, the fitter's piece request, the whole volume's range as ReferenceRange, as P ranks
get from the reduction), then renders each piece alone (the mapper crops to the piece's box
as on its rank; same camera and transfer functions; LastRenderTime and CPU seconds), and
projects P ranks: makespan = the slowest piece; fit speedup = the one-rank fit CPU seconds /
makespan; render speedup = the pieces' sum / makespan; balance = mean / max.
The JSON files of every job stay in --scratch; --report prints the tables from them again.
"""
import argparse
import glob
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.abspath(__file__)


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--plugin", required=True)
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--ranks", default="1 2 4")
    p.add_argument("--node-rms", type=float, default=2.5)
    p.add_argument("--image", type=int, default=1024)
    p.add_argument("--frames", type=int, default=3)
    p.add_argument("--project", type=int, default=64)
    p.add_argument("--mpirun", default="mpirun")
    p.add_argument("--pvbatch", default="pvbatch")
    p.add_argument("--scratch", default="/tmp")
    p.add_argument("--report", action="store_true",
                   help="print the tables from the JSON files of an earlier run in --scratch")
    p.add_argument("--job", choices=["ranks", "project"], help=argparse.SUPPRESS)
    p.add_argument("--out", help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.size < 16 or a.image < 16 or a.frames < 1 or a.project < 0 or a.node_rms <= 0:
        p.error("need --size >= 16, --image >= 16, --frames >= 1, --project >= 0, --node-rms > 0")
    return a


# ---------------------------------------------------------------------------------------------
# Inside pvbatch (rank 0 runs the script; ParaView drives the other ranks).

PROBE = r"""
import resource
from vtkmodules.vtkCommonCore import vtkPoints, vtkDoubleArray
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as sddp
rank = self.GetOutputInformation(0).Get(sddp.UPDATE_PIECE_NUMBER())
out = self.GetOutput()
pts = vtkPoints()
pts.InsertNextPoint(0.0, 0.0, 0.0)
out.SetPoints(pts)
use = resource.getrusage(resource.RUSAGE_SELF)
for name, v in (("rank", rank), ("maxrss_kib", use.ru_maxrss),
                ("cpu_s", use.ru_utime + use.ru_stime)):
    a = vtkDoubleArray()
    a.SetName(name)
    a.InsertNextValue(float(v))
    out.GetPointData().AddArray(a)
"""


def probe_ranks(pvs, sm, source):
    """{rank: (peak RSS MiB, CPU seconds so far)} of every rank, read after `source` is up to
    date."""
    probe = pvs.ProgrammableFilter(Input=source)
    probe.OutputDataSetType = "vtkPolyData"
    probe.Script = PROBE
    probe.UpdatePipeline()
    data = sm.Fetch(probe)
    pd = data.GetPointData()
    out = {}
    for i in range(data.GetNumberOfPoints()):
        out[int(pd.GetArray("rank").GetValue(i))] = (
            pd.GetArray("maxrss_kib").GetValue(i) / 1024.0, pd.GetArray("cpu_s").GetValue(i))
    pvs.Delete(probe)
    return out


def timer_logs(sm):
    """{rank: [lines]} of ParaView's timer log, gathered from every rank."""
    session = sm.ActiveConnection.Session
    info = sm.vtkPVTimerInformation()
    info.SetLogThreshold(0.0)
    session.GatherInformation(session.CLIENT_AND_SERVERS, info, 0)
    return {i: info.GetLog(i).split("\n") for i in range(info.GetNumberOfLogs())}


def seconds(line):
    return float(line.rsplit(",", 1)[1].split()[0])


def parse_log(lines):
    """Fit seconds and, per Still Render, the IceT render and composite seconds of one rank."""
    fit, frames = None, []
    for line in lines:
        s = line.strip()
        if s.startswith("Execute RBFOctreeFit1 ") and not s.startswith("Execute RBFOctreeFit1("):
            fit = seconds(s)
        elif s.startswith("Still Render,"):
            frames.append({"render": 0.0, "composite": 0.0, "still": seconds(s)})
        elif frames and s.startswith("ICET_RENDER_TIME,"):
            frames[-1]["render"] += seconds(s)
        elif frames and s.startswith("ICET_COMPOSITE_TIME,"):
            frames[-1]["composite"] += seconds(s)
    for f in frames:
        if f["render"] == 0.0:  # one rank: no IceT, the still render is the local frame
            f["render"] = f["still"]
    return fit, frames


def job_ranks(a):
    import paraview.simple as pvs
    from paraview import servermanager as sm
    from paraview.benchmark import logbase
    ns = globals()  # LoadPlugin adds the plugin's proxies (RBFOctreeFit) here
    pvs.LoadPlugin(a.plugin, remote=False, ns=ns)
    logbase.maximize_logs()
    ranks = sm.ActiveConnection.GetNumberOfDataPartitions()
    n = a.size
    # Centred: vtkRTAnalyticSource's Gaussian sits at Center, by default the corner sample of
    # this extent, which would put every visible value into the first piece.
    c = (n - 1) / 2.0
    src = pvs.Wavelet(WholeExtent=[0, n - 1, 0, n - 1, 0, n - 1], Center=[c, c, c])
    fit = ns["RBFOctreeFit"](Input=src)
    fit.Scalars = ["POINTS", "RTData"]
    fit.ThresholdMode = "Node RMS"
    fit.Threshold = a.node_rms / 100.0
    before_fit = probe_ranks(pvs, sm, src)  # the source's pieces exist, the fit not yet
    t0 = time.time()
    fit.UpdatePipeline()
    fit_wall = time.time() - t0
    after_fit = probe_ranks(pvs, sm, fit)
    rbfs = fit.GetDataInformation().GetNumberOfCells()

    view = pvs.CreateView("RenderView")
    view.ViewSize = [a.image, a.image]
    view.OrientationAxesVisibility = 0
    rep = pvs.Show(fit, view)
    rep.SetRepresentationType("RBF Volume")
    pvs.ColorBy(rep, ("POINTS", "RTData"))
    lut = pvs.GetColorTransferFunction("RTData")
    lut.ApplyPreset("Viridis (matplotlib)", True)
    lo, hi = lut.RGBPoints[0], lut.RGBPoints[-4]
    pvs.GetOpacityTransferFunction("RTData").Points = [
        lo, 0.0, 0.5, 0.0, lo + 0.5 * (hi - lo), 0.0, 0.5, 0.0, hi, 0.6, 0.5, 0.0]
    rep.Shade = 1
    view.ResetCamera()
    cam = pvs.GetActiveCamera()
    cam.Azimuth(30)
    cam.Elevation(25)
    pvs.Render(view)  # warm-up: delivery, skip grid, transfer-function tables
    before_frames = probe_ranks(pvs, sm, fit)
    walls = []
    for f in range(a.frames):
        cam.Azimuth(0.5)  # a changed camera: a full still render every frame
        t0 = time.time()
        pvs.Render(view)
        walls.append(time.time() - t0)
    logs = timer_logs(sm)  # before anything else renders: the last frames are the timed ones
    after_frames = probe_ranks(pvs, sm, fit)
    pvs.SaveScreenshot(a.out + ".png", view, ImageResolution=[a.image, a.image])
    with open(a.out + ".log", "w") as f:
        for r, lines in logs.items():
            f.write("=== rank %d\n%s\n" % (r, "\n".join(lines)))
    per_rank = {}
    for r, lines in logs.items():
        fit_s, frames = parse_log(lines)
        frames = frames[-a.frames:]
        per_rank[r] = {"fit": fit_s, "render": [f["render"] for f in frames],
                       "composite": [f["composite"] for f in frames],
                       "rss_fit": after_fit[r][0], "rss_render": after_frames[r][0],
                       "fit_cpu": after_fit[r][1] - before_fit[r][1],
                       "frames_cpu": after_frames[r][1] - before_frames[r][1]}
    with open(a.out, "w") as f:
        json.dump({"ranks": ranks, "rbfs": rbfs, "fit_wall": fit_wall, "frame_walls": walls,
                   "per_rank": per_rank}, f)


def job_project(a):
    import paraview.simple as pvs
    pvs.LoadPlugin(a.plugin, remote=False, ns=globals())
    import rbfvolume
    from vtkmodules.vtkImagingCore import vtkRTAnalyticSource
    n = a.size
    src = vtkRTAnalyticSource()
    src.SetWholeExtent(0, n - 1, 0, n - 1, 0, n - 1)
    src.SetCenter((n - 1) / 2.0, (n - 1) / 2.0, (n - 1) / 2.0)  # as the ranks job's Wavelet
    src.Update()
    rng = src.GetOutput().GetPointData().GetScalars().GetRange()
    src.GetOutput().ReleaseData()
    fit = rbfvolume.vtkRBFOctreeFitter()
    fit.SetInputConnection(src.GetOutputPort())
    fit.SetThresholdModeToNodeRMS()
    fit.SetThreshold(a.node_rms / 100.0)
    fit.SetNumberOfThreads(1)
    fit.SetReferenceRange(*rng)
    # The fitter's own RequestData only (StartEvent/EndEvent bracket it; the source's piece is
    # generated before).
    clock = {}
    fit.AddObserver("StartEvent", lambda *_: clock.update(t0=time.time(), c0=time.process_time()))
    fit.AddObserver("EndEvent", lambda *_: clock.update(t1=time.time(), c1=time.process_time()))
    pieces, trees = [], []
    for p in range(a.project):
        fit.UpdatePiece(p, a.project, 0)
        pieces.append({"fit": clock["t1"] - clock["t0"], "cpu": clock["c1"] - clock["c0"],
                       "rbfs": fit.GetOutput().GetNumberOfCells()})
        tree = fit.GetOutput().NewInstance()  # the class of the fitter's own wrapping
        tree.ShallowCopy(fit.GetOutput())
        trees.append(tree)
        print("piece %d/%d: %.2f s (CPU %.2f s), %d RBFs" % (
            p + 1, a.project, pieces[-1]["fit"], pieces[-1]["cpu"], pieces[-1]["rbfs"]),
            flush=True)
    # Each piece's frame alone (the mapper crops to the piece's RBFPieceBounds, as on its
    # rank), the ranks job's camera and transfer functions, one thread: the ray casting each of
    # P ranks would do.
    for p, tree in enumerate(trees):
        pieces[p]["render"], pieces[p]["render_cpu"] = render_piece(a, rbfvolume, tree, rng)
    with open(a.out, "w") as f:
        json.dump({"range": list(rng), "pieces": pieces}, f)


def render_piece(a, rbfvolume, tree, rng):
    """Median seconds of the mapper's ray casting (LastRenderTime) for one piece's octree."""
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
    from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderer,
                                             vtkRenderWindow, vtkVolume, vtkVolumeProperty)
    n = a.size
    lo, hi = rng
    opacity = vtkPiecewiseFunction()
    for x, y in ((lo, 0.0), (lo + 0.5 * (hi - lo), 0.0), (hi, 0.6)):
        opacity.AddPoint(x, y)
    colour = vtkColorTransferFunction()
    colour.AddRGBPoint(lo, 0.27, 0.0, 0.33)
    colour.AddRGBPoint(hi, 0.99, 0.91, 0.14)
    prop = vtkVolumeProperty()
    prop.SetScalarOpacity(opacity)
    prop.SetColor(colour)
    prop.ShadeOn()
    from vtkmodules.vtkCommonExecutionModel import vtkTrivialProducer
    producer = vtkTrivialProducer()  # (SetInputData takes data sets; an HTG is none)
    producer.SetOutput(tree)
    mapper = rbfvolume.vtkRBFVolumeMapper()
    mapper.SetInputConnection(producer.GetOutputPort())
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren = vtkRenderer()
    ren.AddVolume(vol)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.AddRenderer(ren)
    win.SetSize(a.image, a.image)
    whole = [0, n - 1, 0, n - 1, 0, n - 1]
    ren.ResetCamera(whole)
    cam = ren.GetActiveCamera()
    cam.Azimuth(30)
    cam.Elevation(25)
    cam.OrthogonalizeViewUp()
    ren.ResetCameraClippingRange(whole)
    win.Render()  # warm-up
    times, cpus = [], []
    for f in range(a.frames):
        cam.Azimuth(0.5)
        c0 = time.process_time()
        win.Render()
        cpus.append(time.process_time() - c0)
        times.append(mapper.GetLastRenderTime())
    win.Finalize()
    return statistics.median(times), statistics.median(cpus)


# ---------------------------------------------------------------------------------------------
# The driver (any Python 3).

def run_job(a, argv, np_=None):
    env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1",
               OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    # The rbfvolume package of the same build (the projection job uses the fitter directly):
    # <build>/lib/paraview-5.11/plugins/RBFVolume/RBFVolume.so -> <build>/lib/python3*/site-packages
    lib = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(a.plugin)))))
    site = sorted(glob.glob(os.path.join(lib, "python3*", "site-packages")))
    if site:
        env["PYTHONPATH"] = os.pathsep.join([site[-1]] + [env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep)
    cmd = [a.pvbatch, HERE] + argv
    if np_ is not None:
        cmd = [a.mpirun, "-np", str(np_)] + (["--oversubscribe"] if np_ > 2 else []) + cmd
    t0 = time.time()
    p = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True)
    if p.returncode != 0:
        sys.stderr.write(p.stdout[-4000:])
        sys.exit("MPIBenchmark: %s exited with %d" % (" ".join(cmd), p.returncode))
    return time.time() - t0


def med(v):
    return statistics.median(v) if v else float("nan")


def main():
    a = parse_args(sys.argv[1:])
    if a.job == "ranks":
        return job_ranks(a)
    if a.job == "project":
        return job_project(a)
    counts = [int(x) for x in a.ranks.split()]
    if not a.report:
        # The jobs write their JSON and logs here; VTK's writers report a missing folder as
        # "out of disk space".
        os.makedirs(a.scratch, exist_ok=True)
        common = ["--plugin", a.plugin, "--size", str(a.size), "--node-rms", str(a.node_rms),
                  "--image", str(a.image), "--frames", str(a.frames)]
        for n in counts:
            wall = run_job(a, ["--job", "ranks", "--out", rank_json(a, n)] + common, n)
            print("  %d ranks done in %.0f s" % (n, wall), flush=True)
        if a.project:
            run_job(a, ["--job", "project", "--out", project_json(a), "--project",
                        str(a.project)] + common)
    report(a, counts)


def rank_json(a, n):
    return os.path.join(a.scratch, "mpibench-%d-%d.json" % (a.size, n))


def project_json(a):
    return os.path.join(a.scratch, "mpibench-%d-project%d.json" % (a.size, a.project))


def report(a, counts):
    """The tables, from the jobs' JSON files in --scratch."""
    print("volume: Wavelet %d^3 float32 (%.0f MiB), RBF Octree Fit node RMS %g %%, "
          "RBF Volume at %d^2, %d frames, 1 OpenMP thread per rank, %d cores, load %.1f"
          % (a.size, a.size ** 3 * 4 / 2.0 ** 20, a.node_rms, a.image, a.frames,
             os.cpu_count(), os.getloadavg()[0]))
    results = {}
    for n in counts:
        with open(rank_json(a, n)) as f:
            results[n] = json.load(f)
        r = results[n]
        missing = [k for x in r["per_rank"].values() for k, v in x.items() if v in (None, [])]
        if r["ranks"] != n or len(r["per_rank"]) != n or missing:
            sys.exit("MPIBenchmark: the %d-rank job reported %d ranks, %d timer logs, missing "
                     "%s" % (n, r["ranks"], len(r["per_rank"]), sorted(set(missing))))
    print("\n| ranks | rank | fit s | fit CPU s | peak RSS after fit MiB | render s | "
          "composite s (IceT) | CPU s per frame | peak RSS after frames MiB |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n, r in results.items():
        for rank in sorted(r["per_rank"], key=int):
            x = r["per_rank"][rank]
            print("| %d | %s | %.1f | %.1f | %.0f | %.3f | %.3f | %.3f | %.0f |" % (
                n, rank, x["fit"], x["fit_cpu"], x["rss_fit"], med(x["render"]),
                med(x["composite"]), x["frames_cpu"] / a.frames, x["rss_render"]))
    print("\n| ranks | RBFs | fit s (slowest rank) | fit CPU s (slowest rank / sum) | "
          "fit CPU speedup | peak RSS max MiB | frame s | slowest render s | "
          "frame - slowest render s |")
    print("|---|---|---|---|---|---|---|---|---|")
    base = None
    for n, r in results.items():
        pr = r["per_rank"].values()
        cpu = max(x["fit_cpu"] for x in pr)
        if n == 1:
            base = cpu
        frame = med(r["frame_walls"])
        slow = max(med(x["render"]) for x in pr)
        print("| %d | %d | %.1f | %.1f / %.1f | %s | %.0f | %.3f | %.3f | %.3f |" % (
            n, r["rbfs"], max(x["fit"] for x in pr), cpu, sum(x["fit_cpu"] for x in pr),
            ("%.2f" % (base / cpu)) if base else "-", max(x["rss_fit"] for x in pr), frame,
            slow, frame - slow))
    if not a.project or not os.path.exists(project_json(a)):
        return
    with open(project_json(a)) as f:
        pieces = json.load(f)["pieces"]
    print("\n%d pieces, each fitted and then rendered alone in one process, 1 thread "
          "(measured); %d ranks projected from them:\n" % (a.project, a.project))
    print("| work | per piece s: min / median / mean / max | sum | projected makespan "
          "(max) | speedup | balance mean/max |")
    print("|---|---|---|---|---|---|")
    for label, key, ref in (("fit", "cpu", base), ("ray casting (render_cpu)", "render_cpu", None),
                            ("ray casting (LastRenderTime)", "render", None)):
        t = [p[key] for p in pieces]
        ref = ref or sum(t)
        print("| %s | %.3f / %.3f / %.3f / %.3f | %.2f | %.3f | %.1f (vs %s %.2f s) | %.2f |" % (
            label, min(t), med(t), statistics.mean(t), max(t), sum(t), max(t),
            ref / max(t), "the one-rank fit" if key == "cpu" and base else "the sum", ref,
            statistics.mean(t) / max(t)))
    rbfs = [p["rbfs"] for p in pieces]
    print("\nRBFs over the %d pieces: %d (one rank: %d), max/mean %.2f" % (
        a.project, sum(rbfs), results[counts[0]]["rbfs"] if counts else 0,
        max(rbfs) / statistics.mean(rbfs)))


if __name__ == "__main__":
    main()
