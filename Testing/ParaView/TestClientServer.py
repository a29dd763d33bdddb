"""Client-server test: start pvserver on a free loopback port, run TestPlugin.py in a pvpython
client connected to it (fitting and rendering happen on the server), always stop the server.

  python3 TestClientServer.py <pvserver> <pvpython> <tag>
Every step is bounded in time; the server is killed whatever happens.
"""
import os
import socket
import subprocess
import sys
import time

here = os.path.dirname(os.path.abspath(__file__))
pvserver, pvpython, tag = sys.argv[1], sys.argv[2], sys.argv[3]


def free_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def run_once(attempt):
    port = free_port()
    log_path = os.path.join(os.environ.get("RBF_TEST_OUTPUT_DIR", "."),
                            "pvserver-%s-%d.log" % (tag, attempt))
    log = open(log_path, "w")
    # --timeout (minutes) makes the server end even if this driver were killed first.
    server = subprocess.Popen([pvserver, "--server-port=%d" % port, "--force-offscreen-rendering",
                               "--timeout=5"], stdout=log, stderr=subprocess.STDOUT)
    rc = 1
    try:
        # Probing the port would take the server's single client slot: wait for its banner.
        end = time.time() + 60
        ready = False
        while time.time() < end and server.poll() is None:
            log.flush()
            with open(log_path) as f:
                if "Accepting connection" in f.read():
                    ready = True
                    break
            time.sleep(0.2)
        if not ready:
            print("FAIL: pvserver did not start listening on 127.0.0.1:%d (see %s)" % (port, log_path))
            return 1, ""
        print("pvserver listening on 127.0.0.1:%d" % port)
        client = subprocess.run([pvpython, os.path.join(here, "TestPlugin.py"), "client", tag,
                                 str(port)], timeout=420)
        rc = client.returncode
    finally:
        if server.poll() is None:
            server.terminate()
            try:
                server.wait(timeout=10)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait(timeout=10)
        log.close()
    with open(log_path) as f:
        text = f.read()
    print("---- pvserver log ----\n" + text[-3000:])
    if rc == 0 and ("Segmentation" in text or "FATL" in text):
        print("FAIL: the server reported a crash")
        rc = 1
    return rc, text


# Xvfb now and then refuses a new connection ("bad X server connection") when several
# Xvfb servers run on the machine; that aborts pvserver before our code runs. One retry.
rc, text = run_once(1)
if rc != 0 and "bad X server connection" in text:
    print("note: pvserver could not open the X display; retrying once")
    rc, text = run_once(2)
sys.exit(rc)
