#!/usr/bin/env bash
# Screenshot of the ParaView GUI with the plugin and the RBF Volume representation, for the
# docs (not a test: the GUI has no scripted way to report success here).
#   Testing/ParaView/gui_screenshot.sh <build dir> <volume.vti> <out.png> [max seconds]
# Runs its own Xvfb, waits until the GUI has painted the screen (its first CPU ray cast
# blocks it) or the time is up, grabs the screen, then kills the GUI.
set -euo pipefail
build=$(cd "$1" && pwd); vti=$(realpath "$2"); out=$(realpath -m "$3"); wait=${4:-300}
here=$(cd "$(dirname "$0")" && pwd)
export RBF_PARAVIEW_PLUGIN="$build/lib/paraview-5.11/plugins/RBFVolume/RBFVolume.so"
export RBF_GUI_VTI="$vti"
preload=""
[ -e "$build/lib/librbf_expat_reparse_fix.so" ] && preload="$build/lib/librbf_expat_reparse_fix.so"
xvfb-run -a -s "-screen 0 1280x800x24" bash -c "
  env LD_PRELOAD='$preload' paraview --dr --script='$here/gui_screenshot.py' &
  pid=\$!
  sleep 20
  /usr/bin/python3 '$here/xgrab.py' '$out' --wait-painted $wait
  kill \$pid"
