"""Run a ParaView script in a child process and check it survived bad input:
exit status 0, its last line "DONE", and every "EXPECT: <text>" line it printed matched by
an error message in its output (stdout + stderr, where ParaView's error window writes).

  python3 RunExpect.py <pvpython> <script> [args...]
"""
import subprocess
import sys

cmd = sys.argv[1:2] + ["--force-offscreen-rendering"] + sys.argv[2:]
try:
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=240)
except subprocess.TimeoutExpired:
    print("FAIL: %s did not finish in 240 s" % " ".join(cmd))
    sys.exit(1)
out = p.stdout.decode("utf-8", "replace")
print(out)
ok = True
if p.returncode != 0:
    print("FAIL: exit status %d (a crash is a negative status / signal)" % p.returncode)
    ok = False
if not out.rstrip().endswith("DONE"):
    print("FAIL: the script did not reach its end")
    ok = False
errors = [l for l in out.splitlines() if "ERR|" in l or "ERROR" in l]
for line in out.splitlines():
    if line.startswith("EXPECT: "):
        want = line[len("EXPECT: "):].strip().lower()
        if any(want in e.lower() for e in errors):
            print("ok: an error message says '%s'" % want)
        else:
            print("FAIL: no error message says '%s'" % want)
            ok = False
sys.exit(0 if ok else 1)
