#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The CPU targets against both anchors in one run (Docs/Rendering.md, "Benchmark").

At 512^2 on the UNC head (256^3, ct-skin) and R-M (iso), vtkRBFVolumeMapper 4- and 8-sample
(fast evaluation, and the exact evaluator for comparison) against
vtkFixedPointVolumeRayCastMapper on the raw volume, of two VTKs:

- the system VTK that RenderBenchmark links (times from RenderBenchmark itself: both mappers
  in turn in one process);
- the PyPI `vtk` wheel, in a venv this script makes (`/usr/bin/python3 -m venv`, `pip install
  vtk`). The wheel cannot load this project's modules, so it renders only VTK's mapper on the
  same raw volume and the same scenes (camera, sample distance, transfer functions, shading),
  which RenderBenchmark writes with --anchor-out; once with the wheel's default vtkSMPTools
  backend (Sequential: one thread) and once with STDThread on as many threads as the RBF
  mapper's OpenMP.

Prints one table: medians of --frames frames after a warm-up, and the ratios to each anchor.

    /usr/bin/python3 Benchmarks/CpuAnchors.py --build build --data ../shared/data \\
        --cache /tmp/rbf-bench --frames 5

Needs a display for RenderBenchmark (run it under xvfb-run) and network access the first time
(pip). --venv names the venv folder (default BUILD/anchor-venv; kept between runs);
--wheel-threads the wheel's vtkSMPTools thread count (default: the OpenMP thread count, as the
RBF mapper uses).
"""
import argparse
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def ensure_venv(venv):
    py = os.path.join(venv, "bin", "python")
    if not os.path.exists(py):
        subprocess.run(["/usr/bin/python3", "-m", "venv", venv], check=True)
    probe = subprocess.run([py, "-c", "import vtkmodules"], capture_output=True)
    if probe.returncode != 0:
        subprocess.run([py, "-m", "pip", "install", "--quiet", "vtk"], check=True)
    return py


def parse_rbf_table(text):
    """Rows of RenderBenchmark's table: (data label, style, blend) -> (rbf ms, exact ms, vtk ms)."""
    rows = {}
    for line in text.splitlines():
        if not line.startswith("| ") or line.startswith("| data") or "skipped" in line:
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        # data, style, blend, LOD, sample dist, RBF ms, RBF exact ms, VTK ms, ratio, MB, MB
        if len(cells) < 11:
            continue
        rows[(cells[0], cells[1], int(cells[2]))] = (float(cells[5]), float(cells[6]),
                                                   float(cells[7]))
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--data", default=os.path.join(HERE, "..", "..", "shared", "data"))
    ap.add_argument("--cache", default="/tmp/rbf-bench")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--venv", default=None)
    ap.add_argument("--wheel-threads", type=int, default=0)
    ap.add_argument("--datasets", default="unc,rm")
    a = ap.parse_args()
    bench = os.path.join(a.build, "bin", "RenderBenchmark")
    if not os.path.exists(bench):
        sys.exit(f"{bench} not found: build the RenderBenchmark target first")
    for f in ("ct_head_unc.vti", "richtmyer_meshkov_256x256x240.vti"):
        if not os.path.exists(os.path.join(a.data, f)):
            print(f"skipped: {a.data}/{f} not found")
            return 0
    venv = a.venv or os.path.join(a.build, "anchor-venv")
    wheel_py = ensure_venv(venv)
    scenes_dir = os.path.join(a.cache, "anchor-scenes")
    threads = a.wheel_threads or int(os.environ.get("OMP_NUM_THREADS", os.cpu_count() or 1))

    r = subprocess.run([bench, "--data", a.data, "--cache", a.cache, "--size", str(a.size),
                        "--frames", str(a.frames), "--datasets", a.datasets, "--quick",
                        "--blends", "4,8", "--exact-ab", "--anchor-out", scenes_dir],
                       capture_output=True, text=True)
    sys.stdout.write(r.stdout)
    if r.returncode != 0:
        sys.stderr.write(r.stderr)
        sys.exit("RenderBenchmark failed")
    rbf = parse_rbf_table(r.stdout)

    w = subprocess.run([wheel_py, os.path.join(HERE, "wheel_fixedpoint.py"), scenes_dir,
                        str(a.frames), str(threads)], capture_output=True, text=True)
    sys.stdout.write(w.stdout)
    if w.returncode != 0:
        sys.stderr.write(w.stderr)
        sys.exit("the wheel's run failed")
    wheel = {}
    for line in w.stdout.splitlines():
        m = re.match(r"wheel (\S+) (\S+) (\S+) (\d+) ([\d.]+)", line)
        if m:
            key = (m.group(2), m.group(3), int(m.group(4)))
            wheel.setdefault(key, {})[m.group(1)] = float(m.group(5))
    version = re.search(r"# wheel: VTK (\S+)", w.stdout)
    names = {"unc256": "UNC Head 256^3", "rm256": "LLNL R-M 256^2x240"}

    v = version.group(1) if version else "?"
    print(f"\n| data | style | blend | RBF fast ms | RBF exact ms | system VTK ms | "
          f"wheel {v} ms (Sequential) | wheel {v} ms (STDThread, {threads}) | fast / system | "
          f"fast / wheel | fast / wheel threaded | exact / wheel threaded |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (name, style, blend), by in sorted(wheel.items()):
        key = (names[name], style, blend)
        if key not in rbf or "Sequential" not in by:
            continue
        fast, exact, system = rbf[key]
        seq, thr = by["Sequential"], by.get("STDThread", float("nan"))
        print(f"| {names[name]} | {style} | {blend} | {fast:.0f} | {exact:.0f} | {system:.0f} | "
              f"{seq:.0f} | {thr:.0f} | {fast / system:.2f} | {fast / seq:.2f} | "
              f"{fast / thr:.2f} | {exact / thr:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
