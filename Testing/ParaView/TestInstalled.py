"""Install the build into a fresh prefix and use it from there, as a user would:
PV_PLUGIN_PATH=<prefix>/lib/paraview-X.Y/plugins/RBFVolume makes pvpython load the plugin
by itself (no LoadPlugin), and PYTHONPATH=<prefix>/lib/python3.X/site-packages gives
/usr/bin/python3 the rbfvolume package from the install tree (not the build tree).

  python3 TestInstalled.py <cmake> <build dir> <pvpython> <plugin subdir> <python site>
"""
import os
import shutil
import subprocess
import sys
import tempfile

cmake, build, pvpython, plugin_subdir, site = sys.argv[1:6]
prefix = tempfile.mkdtemp(prefix="rbf-install-")
ok = False
try:
    r = subprocess.run([cmake, "--install", build, "--prefix", prefix], stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, timeout=300)
    if r.returncode != 0:
        print(r.stdout.decode()[-3000:])
        print("FAIL: cmake --install failed")
        sys.exit(1)
    plugin_dir = os.path.join(prefix, plugin_subdir, "RBFVolume")
    py_site = os.path.join(prefix, site)
    print("installed to " + prefix)
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    env["PV_PLUGIN_PATH"] = plugin_dir
    script = ("from paraview.simple import *\n"
              "import sys\n"
              "missing = [p for p in ('RBFOctreeFit', 'RBFOctreeReader', 'RBFOctreeSample')"
              " if p not in globals()]\n"
              "print('missing proxies:', missing)\n"
              "sys.exit(1 if missing else 0)\n")
    r1 = subprocess.run([pvpython, "-c", script], env=env, timeout=120)
    print("pvpython with PV_PLUGIN_PATH: exit %d" % r1.returncode)
    env2 = dict(os.environ)
    env2["PYTHONPATH"] = py_site
    check = ("import rbfvolume, sys\n"
             "print(rbfvolume.__file__)\n"
             "sys.exit(0 if rbfvolume.__file__.startswith(%r) and"
             " hasattr(rbfvolume, 'vtkRBFOctreeFitter') and"
             " hasattr(rbfvolume, 'vtkRBFVolumeMapper') else 1)\n" % prefix)
    r2 = subprocess.run([sys.executable, "-c", check], env=env2, timeout=120)
    print("python3 import from the install tree: exit %d" % r2.returncode)
    ok = r1.returncode == 0 and r2.returncode == 0
finally:
    shutil.rmtree(prefix, ignore_errors=True)
print("DONE" if ok else "FAIL: the installed plugin or package does not load")
sys.exit(0 if ok else 1)
