"""Run a test command; run it once more if, and only if, it failed because the X server
refused a connection ("bad X server connection": VTK then aborts before any test code runs).
Seen now and then when several Xvfb servers share a loaded machine; any other failure is
reported as is.

  python3 xretry.py <command> [args...]
"""
import subprocess
import sys


def run():
    p = subprocess.run(sys.argv[1:], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    text = p.stdout.decode("utf-8", "replace")
    sys.stdout.write(text)
    sys.stdout.flush()
    return p.returncode, text


rc, text = run()
if rc != 0 and "bad X server connection" in text:
    print("note: the X server refused a connection; running the test once more")
    rc, text = run()
sys.exit(rc)
