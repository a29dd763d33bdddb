"""MPI test of the RBF Volume representation: the same scene rendered by 1 and by N pvbatch
ranks (mpirun -np N, ParaView's ordered compositing) must give the same picture.

  python3 TestParallel.py <mpirun> <pvbatch> <mode> <min PSNR> <max band> <N> [<N> ...]

Runs parallel_render.py (a Wavelet split into one piece per rank, shown as RBF Volume,
coloured by RTData) with 1 rank and with each N, then checks each N-rank image against the
1-rank image: PSNR >= <min PSNR> dB, and over the image of the faces that the pieces share,
widened by 3 pixels (where a seam would show), no pixel channel off by more than
<max band>/255 (mode "whole", where only the rendering may differ: 45 dB and 8/255). The colour
range must be the fitted array's over all ranks (RTData's, the same for every N).
Every run is bounded in time; mpirun's process group is killed on every exit path.
"""
import json
import os
import signal
import subprocess
import sys

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "Python"))
import rbftesting as t  # noqa: E402

mpirun, pvbatch, mode = sys.argv[1], sys.argv[2], sys.argv[3]
# "pieces@server": the N-rank pictures come from a pvpython client of mpirun -np N pvserver
# on a free loopback port (pvbatch's directory must hold pvpython and pvserver).
client_server = mode.endswith("@server")
mode = mode.split("@")[0]
MIN_PSNR, MAX_BAND = float(sys.argv[4]), float(sys.argv[5])
counts = [int(n) for n in sys.argv[6:]]
out = t.output_dir()
BAND = 3


def run(n, server=False):
    if server:
        return run_server(n)
    png = os.path.join(out, "parallel-%s-%d.png" % (mode, n))
    meta = os.path.join(out, "parallel-%s-%d.json" % (mode, n))
    for f in (png, meta):
        if os.path.exists(f):
            os.remove(f)
    cmd = [mpirun, "-np", str(n)] + (["--oversubscribe"] if n > 1 else []) + [
        pvbatch, os.path.join(here, "parallel_render.py"), mode, png, meta, "32"]
    p, text = launch(cmd)
    if p.returncode != 0 and "bad X server connection" in text:
        # Xvfb now and then refuses a connection on a loaded machine (Testing/Python/xretry.py)
        print("note: the X server refused a connection; running once more")
        p, text = launch(cmd)
    print("\n".join(line for line in text.splitlines() if not line.lstrip().startswith(
        tuple("0123456789")) or "ranks" in line)[-3000:])
    t.check(p.returncode == 0 and os.path.exists(png) and os.path.exists(meta),
            "mpirun -np %d pvbatch rendered (exit %s)" % (n, p.returncode))
    with open(meta) as f:
        info = json.load(f)
    t.check(info["ranks"] == n, "%d ranks took part" % n)
    return t.read_png(png), info


def free_port():
    import socket
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    sock.close()
    return port


def run_server(n, attempt=1):
    """mpirun -np n pvserver and a pvpython client rendering the scene; the server's whole
    process group is killed on every way out."""
    import time
    bindir = os.path.dirname(pvbatch)
    png = os.path.join(out, "parallel-%s-server-%d.png" % (mode, n))
    meta = os.path.join(out, "parallel-%s-server-%d.json" % (mode, n))
    log_path = os.path.join(out, "pvserver-mpi-%d-%d.log" % (n, attempt))
    for f in (png, meta):
        if os.path.exists(f):
            os.remove(f)
    port = free_port()
    log = open(log_path, "w")
    # --timeout (minutes): the server ends by itself even if this driver were killed first.
    server = subprocess.Popen([mpirun, "-np", str(n), "--oversubscribe",
                               os.path.join(bindir, "pvserver"), "--server-port=%d" % port,
                               "--force-offscreen-rendering", "--timeout=5"],
                              stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    rc, text = 1, ""
    try:
        end = time.time() + 90
        ready = False
        while time.time() < end and server.poll() is None:
            log.flush()
            with open(log_path) as f:
                if "Accepting connection" in f.read():
                    ready = True
                    break
            time.sleep(0.2)
        if ready:
            print("mpirun -np %d pvserver listening on 127.0.0.1:%d" % (n, port), flush=True)
            p, text = launch([os.path.join(bindir, "pvpython"),
                              os.path.join(here, "parallel_render.py"), "--connect",
                              "127.0.0.1:%d" % port, mode, png, meta, "32"])
            rc = p.returncode
    finally:
        if server.poll() is None:
            os.killpg(server.pid, signal.SIGTERM)
            try:
                server.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(server.pid, signal.SIGKILL)
                server.wait()
        log.close()
    with open(log_path) as f:
        server_text = f.read()
    if rc != 0 and attempt == 1 and "bad X server connection" in server_text + text:
        print("note: the X server refused a connection; running once more")
        return run_server(n, 2)
    print(text[-2000:])
    print("---- pvserver log ----\n" + server_text[-2000:])
    t.check(rc == 0 and os.path.exists(png) and os.path.exists(meta),
            "pvpython client of mpirun -np %d pvserver rendered (exit %s)" % (n, rc))
    with open(meta) as f:
        info = json.load(f)
    t.check(info["ranks"] == n, "%d server ranks took part" % n)
    return t.read_png(png), info


def launch(cmd):
    print("running: " + " ".join(cmd), flush=True)
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         start_new_session=True)
    try:
        text, _ = p.communicate(timeout=240)
    except subprocess.TimeoutExpired:
        text = b""
        print("FAIL: %s did not finish in 240 s" % " ".join(cmd[:3]))
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    return p, text.decode("utf-8", "replace")


def face_mask(faces, h, w):
    """Pixels inside the projected shared faces, widened by BAND pixels (rows from the top)."""
    import numpy as np
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    mask = np.zeros((h, w), bool)
    for f in faces:
        pts = np.array(f)
        pos = np.ones((h, w), bool)
        neg = np.ones((h, w), bool)
        for i in range(len(pts)):
            x0, y0 = pts[i]
            x1, y1 = pts[(i + 1) % len(pts)]
            e = np.hypot(x1 - x0, y1 - y0) or 1.0
            c = ((x1 - x0) * (yy - y0) - (y1 - y0) * (xx - x0)) / e  # signed distance
            pos &= c >= -BAND
            neg &= c <= BAND
        mask |= pos | neg
    return mask[::-1]


import numpy as np  # noqa: E402

ref, ref_info = run(1)
t.check(t.not_blank(ref, [0, 0, 0])[0], "the 1-rank image shows the volume")
for n in counts:
    img, info = run(n, client_server)
    t.check(abs(info["range"][0] - ref_info["range"][0]) < 1e-6 * abs(ref_info["range"][0]) + 1e-9
            and abs(info["range"][1] - ref_info["range"][1]) < 1e-6 * abs(ref_info["range"][1]),
            "%d ranks: colour range of RTData %g..%g is the 1-rank one (over all ranks)"
            % (n, info["range"][0], info["range"][1]))
    t.check(len(info["faces"]) >= n - 1, "%d ranks: %d shared faces" % (n, len(info["faces"])))
    diff = np.abs(ref[:, :, :3] - img[:, :, :3]).max(axis=2) * 255.0
    mask = face_mask(info["faces"], diff.shape[0], diff.shape[1])
    value = t.psnr(t.rgb(ref), t.rgb(img))
    band = diff[mask].max() if mask.any() else 0.0
    print("%s, %d ranks: PSNR %.2f dB, max channel difference %.0f/255 overall, %.0f/255 over "
          "the %d pixels of the shared faces" % (mode, n, value, diff.max(), band, mask.sum()))
    t.check(mask.sum() > 100, "%d ranks: the shared faces cover the image" % n)
    t.check(value >= MIN_PSNR, "%d ranks: PSNR %.2f >= %g dB against 1 rank" % (n, value, MIN_PSNR))
    t.check(band <= MAX_BAND, "%d ranks: along the rank boundaries every channel within %g/255 "
            "(max %.0f)" % (n, MAX_BAND, band))
