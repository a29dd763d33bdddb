#!/usr/bin/python3
"""Run the commands of the README and Docs/*.md, and check that the pages read as reference.

  doctest.py commands  --source SRC --build BUILD --work DIR [--python PY] [--preload LIB]
                       [--page README.md ...] [--list]
  doctest.py reference --source SRC

Conventions (Docs/DEVELOPING.md, "Docs that run"):
- Every fenced code block names its language. Blocks in `sh` are shell commands, blocks in
  `python` are complete VTK Python scripts; both run. Other languages (`text`, `json`,
  `cmake`, ...) are never run.
- Commands are written relative to the repository root with the build in `build/`. Each page
  runs in its own scratch folder (DIR/<page>) that links every top-level entry of the source
  tree and links `build` to BUILD, so outputs land in the scratch folder and a page's blocks
  run in order, each one seeing the files the earlier ones wrote.
- `sh` blocks run with `bash -e -o pipefail`; `python` blocks with PY (Debian's
  /usr/bin/python3) under `xvfb-run -a`, with PYTHONPATH=build/lib/python3.11/site-packages
  and the expat workaround preloaded only where the build's rbfvolume package cannot apply
  it itself (Docs/Python.md).
- Blocks that call pvbatch or pvpython are reported as skipped where ParaView is not
  installed (the plain VTK 9.1 stage of CI).
- A block that cannot run in a build tree with only Data/ (it needs ../shared/data, a GPU,
  a long benchmark, or it installs packages) has `<!-- docs-test: skip (reason) -->` as the
  last non-blank line before its fence; it is reported as skipped with the reason.
The `commands` run fails when any block fails, or when a skip marker has no reason.
"""
import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import time

FENCE = re.compile(r"^(\s*)(```+)\s*([A-Za-z0-9_+-]*)\s*$")
MARKER = re.compile(r"^\s*<!--\s*docs-test:\s*(\w+)\s*(?:\((.*)\))?\s*-->\s*$")
RUNNABLE = ("sh", "python")
BLOCK_TIMEOUT_S = 600

# What reference pages do not contain: numbered rounds of work, dated attempts, commit
# hashes as history, and the environment switches the library no longer has.
FORBIDDEN = [
    (re.compile(r"\bsessions?\s+\d+", re.I), "numbered round of work"),
    (re.compile(r"\b(19|20)\d\d-[01]\d-[0-3]\d\b"), "dated entry"),
    (re.compile(r"\b(RBF_CPU_SIMD|RBF_CUDA_KERNEL|RBF_CUDA_WAVEFRONT\w*|RBF_CUDA_TERMS|"
                r"RBF_CUDA_TAILS|RBF_CUDA_SKIPGRID|RBF_FIT_\w+)\b"), "removed environment switch"),
    (re.compile(r"bisect-build\.sh"), "removed script"),
    (re.compile(r"Former README paragraphs|Benchmark history", re.I), "history section"),
    (re.compile(r"(?<![0-9A-Za-z_x/.#-])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,12}"
                r"(?![0-9A-Za-z_])"), "commit hash"),
]


class Block:
    def __init__(self, page, line, lang, text, marker, reason):
        self.page, self.line, self.lang, self.text = page, line, lang, text
        self.marker, self.reason = marker, reason

    def where(self):
        return "%s:%d" % (self.page, self.line)


def pages(source, only):
    names = ["README.md"] + sorted(
        os.path.join("Docs", f) for f in os.listdir(os.path.join(source, "Docs"))
        if f.endswith(".md"))
    return [n for n in names if not only or n in only]


def parse(source, page, problems):
    with open(os.path.join(source, page), encoding="utf-8") as f:
        lines = f.read().split("\n")
    blocks, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, fence, lang = m.group(1), m.group(2), m.group(3)
        start = i + 1
        body = []
        i += 1
        while i < len(lines) and not (lines[i].strip().startswith(fence) and
                                      lines[i].strip().strip("`") == ""):
            text = lines[i]
            body.append(text[len(indent):] if text.startswith(indent) else text.lstrip())
            i += 1
        i += 1  # closing fence
        j = start - 2
        while j >= 0 and not lines[j].strip():
            j -= 1
        marker, reason = None, None
        if j >= 0:
            mm = MARKER.match(lines[j])
            if mm:
                marker, reason = mm.group(1), (mm.group(2) or "").strip()
        if not lang:
            problems.append("%s:%d: fenced block without a language (sh, python, text, ...)"
                            % (page, start))
        if marker is not None and (marker != "skip" or not reason):
            problems.append("%s:%d: marker must be '<!-- docs-test: skip (reason) -->'"
                            % (page, start))
        blocks.append(Block(page, start, lang, "\n".join(body) + "\n", marker, reason))
    return blocks


def scratch(work, source, build, page):
    d = os.path.join(work, page.replace("/", "_").replace(".md", ""))
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    for entry in os.listdir(source):
        if entry in ("build", ".git") or entry.startswith("build-"):
            continue
        os.symlink(os.path.join(source, entry), os.path.join(d, entry))
    os.symlink(build, os.path.join(d, "build"))
    return d


def needs_missing(b, args):
    """Why a block cannot run in this build (ParaView blocks in a plain-VTK build), or None."""
    if re.search(r"\b(pvbatch|pvpython)\b", b.text):
        if not shutil.which("pvbatch"):
            return "needs ParaView (pvbatch not found): a plain-VTK build"
        # pvbatch can outlive python3-paraview when the plain VTK set replaces it.
        plugins = os.path.join(args.build, "lib", "paraview-*", "plugins", "RBFVolume",
                               "RBFVolume.so")
        if not glob.glob(plugins):
            return "needs ParaView: this build has no ParaView plugin (a plain-VTK build)"
    return None


def package_applies_fix(cwd):
    """Whether the build's rbfvolume package loads the expat workaround itself."""
    init = os.path.join(cwd, "build/lib/python3.11/site-packages/rbfvolume/__init__.py")
    try:
        with open(init, encoding="utf-8") as f:
            return "EXPAT_FIX_ACTIVE" in f.read()
    except OSError:
        return False


def run_block(b, cwd, args):
    env = dict(os.environ)
    env.pop("LD_PRELOAD", None)  # each command says what it preloads, and where
    if b.lang == "sh":
        cmd = ["bash", "-e", "-o", "pipefail", "-c", b.text]
    else:
        script = os.path.join(cwd, "docs-block-%d.py" % b.line)
        with open(script, "w", encoding="utf-8") as f:
            f.write(b.text)
        cmd = ["xvfb-run", "-a", "env",
               "PYTHONPATH=" + os.path.join(cwd, "build/lib/python3.11/site-packages")]
        if args.preload and os.path.exists(args.preload) and not package_applies_fix(cwd):
            cmd.append("LD_PRELOAD=" + args.preload)
        cmd += [args.python, script]
    t0 = time.time()
    try:
        p = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, timeout=BLOCK_TIMEOUT_S)
        rc, out = p.returncode, p.stdout.decode("utf-8", "replace")
    except subprocess.TimeoutExpired as e:
        rc, out = "timeout", (e.stdout or b"").decode("utf-8", "replace")
    return rc, out, time.time() - t0


def commands(args):
    problems, todo = [], []
    for page in pages(args.source, args.page):
        todo.append((page, parse(args.source, page, problems)))
    ran = skipped = failed = 0
    for page, blocks in todo:
        runnable = [b for b in blocks if b.lang in RUNNABLE]
        if not runnable:
            continue
        cwd = None if args.list else scratch(args.work, args.source, args.build, page)
        for b in runnable:
            if b.marker == "skip":
                print("SKIP %s (%s): %s" % (b.where(), b.lang, b.reason))
                skipped += 1
                continue
            missing = needs_missing(b, args)
            if missing:
                print("SKIP %s (%s): %s" % (b.where(), b.lang, missing))
                skipped += 1
                continue
            if args.list:
                print("RUN  %s (%s)\n%s" % (b.where(), b.lang, b.text))
                continue
            print("RUN  %s (%s)" % (b.where(), b.lang), flush=True)
            rc, out, secs = run_block(b, cwd, args)
            ran += 1
            if rc == 0:
                print("  ok (%.1f s)" % secs, flush=True)
            else:
                failed += 1
                print("  FAILED (exit %s, %.1f s): the block\n%s  printed\n%s"
                      % (rc, secs, "".join("    " + l + "\n" for l in b.text.splitlines()),
                         "".join("    " + l + "\n" for l in out.splitlines()[-60:])),
                      flush=True)
    for p in problems:
        print("ERROR " + p)
    print("docs: %d blocks run, %d failed, %d skipped, %d marker/fence problems"
          % (ran, failed, skipped, len(problems)))
    return 1 if failed or problems else 0


def reference(args):
    bad = 0
    for page in pages(args.source, None):
        with open(os.path.join(args.source, page), encoding="utf-8") as f:
            for n, line in enumerate(f, 1):
                for rx, what in FORBIDDEN:
                    m = rx.search(line)
                    if m:
                        print("%s:%d: %s: '%s'" % (page, n, what, m.group(0)))
                        bad += 1
    print("docs: %d lines that read as history" % bad)
    return 1 if bad else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=["commands", "reference"])
    ap.add_argument("--source", required=True)
    ap.add_argument("--build")
    ap.add_argument("--work")
    ap.add_argument("--python", default="/usr/bin/python3")
    ap.add_argument("--preload", default="")
    ap.add_argument("--page", action="append", help="only this page (repeatable)")
    ap.add_argument("--list", action="store_true", help="print the blocks, run nothing")
    args = ap.parse_args()
    args.source = os.path.abspath(args.source)
    if args.mode == "reference":
        return reference(args)
    if not args.build or not (args.work or args.list):
        ap.error("commands needs --build and --work")
    args.build = os.path.abspath(args.build)
    if args.work:
        args.work = os.path.abspath(args.work)
    return commands(args)


if __name__ == "__main__":
    sys.exit(main())
