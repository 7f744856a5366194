#!/usr/bin/env python3
"""Runs every shell block of one documentation page, in order, and checks what each did.

    run_docs.py --source SRC --build BUILD --shared SHARED PAGE.md

A scratch folder is made to look like the repository root (build/, scripts/,
models/, web/, blender/ and tests/ are links into SRC and BUILD, ../shared beside it is
a link to SHARED), so the commands run as printed. Blocks tagged sh, bash,
shell or untagged run, python blocks annotated `python` (under python3, as a
reader pastes them) and python blocks annotated `blender` (in Debian's Blender,
`blender -b --factory-startup --python`, its user scripts and config in the
scratch folder); text, json, other python and the rest are read only. A block
may be preceded by an annotation, `<!-- docs-test: CHECK; CHECK ... -->`, that
says what to check after it ran (see docs/guide/README.md, "How these pages are
tested", for the checks and the substitutions made to keep sizes tiny).
A failure names the page, the block's first line and its output; exit 1.
"""
import argparse
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

RUN_TAGS = {"", "sh", "bash", "shell"}
BLOCK_TIMEOUT_S = 300


class Failure(Exception):
    pass


def parse_blocks(text):
    """Yields (line, tag, body, annotation) for every fenced block of a page."""
    lines = text.split("\n")
    i, pending = 0, None
    while i < len(lines):
        line = lines[i]
        m = re.match(r"\s*<!--\s*docs-test:(.*?)-->\s*$", line)
        if m:
            pending = m.group(1).strip()
        elif line.startswith("```"):
            tag, start, body = line[3:].strip(), i + 1, []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            yield start, tag, "\n".join(body), pending or ""
            pending = None
        elif line.strip():
            pending = None if not line.lstrip().startswith("<!--") else pending
        i += 1


def shrink(script):
    """The documented substitutions that keep a block small (docs/guide/README.md)."""
    def steps(m):
        return f"--steps {max(2, math.ceil(int(m.group(1)) / 100))}"
    s = re.sub(r"--steps (\d+)", steps, script)
    s = re.sub(r"--frames ([1-9]\d*)", lambda m: f"--frames {min(int(m.group(1)), 300)}", s)
    s = re.sub(r"(chor eval .*?)--seconds \d+", r"\1--seconds 8", s, flags=re.S)
    s = re.sub(r"^scripts/setup\.sh && ", "", s, flags=re.M)
    s = re.sub(r"^npm ci --prefix web.*$", "test -d web/node_modules/three", s, flags=re.M)
    s = re.sub(r"^ctest --test-dir build --output-on-failure.*$",
               "ctest --test-dir build -N | tee .ctest-list", s, flags=re.M)
    return s


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_script(script, cwd, env, timeout, background=False):
    full = "set -eo pipefail\n" + script + "\n"
    proc = subprocess.Popen(["bash", "-c", full], cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    if background:
        return proc
    try:
        out, _ = proc.communicate(timeout=timeout)
        return proc.returncode, out, False
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGTERM)
        out, _ = proc.communicate()
        return None, out, True


def check_file(path, cwd, build):
    full = os.path.join(cwd, path)
    if not os.path.exists(full) or (os.path.isfile(full) and os.path.getsize(full) == 0):
        raise Failure(f"expected file {path} is missing or empty")
    if path.endswith(".npy"):
        import numpy as np
        a = np.load(full)
        if a.size == 0 or not np.isfinite(a).all():
            raise Failure(f"{path}: empty or not finite ({a.shape})")
    elif path.endswith((".bvh", ".csv")) or (path.endswith(".json") and os.path.exists(full[:-5] + ".npy")) \
            or os.path.isdir(full) and os.path.exists(os.path.join(full, "corpus.json")):
        r = subprocess.run([os.path.join(build, "chor"), "info", full], capture_output=True, text=True)
        if r.returncode != 0:
            raise Failure(f"chor info {path} failed: {r.stdout}{r.stderr}")
    elif path.endswith(".json"):
        import json
        json.load(open(full))
    elif path.endswith((".mp4", ".gif")):
        r = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-show_entries", "stream=nb_read_frames",
                            "-of", "csv=p=0", full], capture_output=True, text=True)
        if r.returncode != 0 or int(r.stdout.strip() or 0) < 2:
            raise Failure(f"{path}: not a video ffprobe can read ({r.stdout}{r.stderr})")


def video_frames(path, size=(320, 240), fps=15):
    import numpy as np
    w, h = size
    raw = subprocess.run(["ffmpeg", "-v", "error", "-i", path, "-vf", f"fps={fps},scale={w}:{h}", "-f", "rawvideo",
                          "-pix_fmt", "rgb24", "-"], capture_output=True, check=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, h, w, 3)


def check_both_move(path, cwd):
    """Both figures (chor render's first two colours) move in the first and in the last quarter of the video."""
    import numpy as np
    frames = video_frames(os.path.join(cwd, path))
    n = len(frames)
    if n < 8:
        raise Failure(f"{path}: only {n} frames")
    colours = {"first dancer (blue)": (31, 119, 180), "second dancer (orange)": (255, 127, 14)}
    for name, rgb in colours.items():
        for quarter, (a, b) in {"first": (0, n // 4), "last": (n - n // 4, n)}.items():
            part = frames[a:b].astype(np.int16)
            mask = np.abs(part - np.array(rgb, np.int16)).sum(axis=3) < 60
            changed = [int((mask[t] ^ mask[t + 1]).sum()) for t in range(len(mask) - 1)]
            moving = sum(c > 20 for c in changed)
            if mask.sum(axis=(1, 2)).min() < 30 or moving < 0.8 * len(changed):
                raise Failure(f"{path}: the {name} does not move through the {quarter} quarter "
                              f"(its pixels: {mask.sum(axis=(1, 2))[:8].tolist()}..., changed per frame: "
                              f"{changed[:8]}...)")


def apply_checks(annotation, out, cwd, build, env):
    for check in filter(None, (c.strip() for c in annotation.split(";"))):
        word, _, rest = check.partition(" ")
        if word == "files":
            for p in rest.split():
                check_file(p, cwd, build)
        elif word == "output":
            if not re.search(rest, out):
                raise Failure(f"the output does not match /{rest}/")
        elif word == "scene":  # every render's scene line: frames and seconds
            scenes = re.findall(r"scene\s+(\d+) figure\(s\), (\d+) frames \(([\d.]+) s", out)
            want = [x for x in rest.split()]
            got = [f"{f}x{s}" for f, _, s in scenes]
            if got != want:
                raise Failure(f"render scenes {got}, expected {want} (figures x seconds)")
        elif word == "both-move":
            check_both_move(rest, cwd)
        elif word == "tests-listed":
            m = re.search(r"Total Tests: (\d+)", open(os.path.join(cwd, ".ctest-list")).read())
            if not m or int(m.group(1)) < int(rest):
                raise Failure(f"ctest lists {m.group(1) if m else 'no'} tests, expected at least {rest}")
        elif word in ("timeout", "osc", "needs", "studio", "fixture", "python", "blender"):
            pass
        else:
            raise Failure(f"unknown docs-test check '{word}'")


def options(annotation):
    found = {}
    for check in filter(None, (c.strip() for c in annotation.split(";"))):
        word, _, rest = check.partition(" ")
        found.setdefault(word, []).append(rest)
    return found


def run_studio(script, cwd, env, kind):
    script = re.sub(r"(build/chor studio[^\n]*)", r"\1 --port 0", script)
    proc = run_script(script, cwd, env, 0, background=True)
    try:
        import threading
        lines = []
        threading.Thread(target=lambda: [lines.append(l) for l in proc.stdout], daemon=True).start()
        deadline, url = time.time() + 60, None
        while time.time() < deadline and url is None:
            m = re.search(r"open (http://[\d.]+:\d+/)", "".join(lines))
            url = m.group(1) if m else None
            if proc.poll() is not None and url is None:
                raise Failure(f"the studio exited ({proc.returncode}):\n{''.join(lines)}")
            time.sleep(0.2)
        seen = "".join(lines)
        if url is None:
            raise Failure(f"the studio printed no address in 60 s:\n{seen}")
        import json
        status = json.load(urllib.request.urlopen(url + "api/status", timeout=30))
        files = json.load(urllib.request.urlopen(url + "api/files", timeout=30))
        page = urllib.request.urlopen(url, timeout=30).read()
        if (status.get("model") or {}).get("kind") != kind or not files.get("files") or b"<html" not in page.lower():
            raise Failure(f"the studio answered oddly: status {status} (expected a {kind} model), "
                          f"{len(files.get('files', []))} files")
        return f"{seen}\nGET /api/status: {status.get('model')}\nGET /api/files: {len(files['files'])} files"
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait()


def blender_script(body, cwd, env):
    """A shell line that runs body in Blender's Python, add-ons installed into the scratch folder."""
    blender = env.get("CHOR_BLENDER") or shutil.which("blender")
    if not blender:
        raise Failure("a blender block needs Blender (apt-get install blender); annotate it `needs blender`")
    fd, path = tempfile.mkstemp(suffix=".py", dir=cwd)
    with os.fdopen(fd, "w") as f:
        f.write(body)
    user = os.path.join(cwd, ".blender-user")
    return (f"BLENDER_USER_SCRIPTS={user}/scripts BLENDER_USER_CONFIG={user}/config {blender} -b "
            f"--factory-startup -noaudio --python-exit-code 1 --python {path}")


def run_block(tag, body, annotation, cwd, env, build):
    opts = options(annotation)
    if "needs" in opts and "blender" in opts["needs"]:
        blender = env.get("CHOR_BLENDER") or shutil.which("blender")
        if not blender:
            if env.get("CHOR_REQUIRE_BLENDER") == "1":
                raise Failure("needs Blender, which is not installed (CHOR_REQUIRE_BLENDER=1)")
            return "skipped: needs Blender (apt-get install blender); CHOR_REQUIRE_BLENDER=1 makes this a failure"
    for spec in opts.get("fixture", []):  # NAME=PATH: a file a reader brings (their own recording)
        name, _, target = spec.partition("=")
        os.makedirs(os.path.dirname(os.path.join(cwd, name)) or cwd, exist_ok=True)
        shutil.copyfile(os.path.join(cwd, target), os.path.join(cwd, name))
    if tag != "python":
        script = shrink(body)
    elif "blender" in opts:
        script = blender_script(body, cwd, env)
    else:
        script = f"python3 - <<'CHOR_DOCS_PYTHON'\n{body}\nCHOR_DOCS_PYTHON"
    dump = None
    if "osc" in opts:
        port = free_port()
        script = script.replace("127.0.0.1:9000", f"127.0.0.1:{port}")
        dump = subprocess.Popen(["oscdump", str(port)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, start_new_session=True)
        time.sleep(0.3)
    if "studio" in opts:
        out = run_studio(script, cwd, env, (opts["studio"][0] or "solo").strip())
    else:
        limit = float(opts["timeout"][0]) if "timeout" in opts else BLOCK_TIMEOUT_S
        rc, out, timed_out = run_script(script, cwd, env, limit)
        if timed_out and "timeout" not in opts:
            raise Failure(f"timed out after {limit:.0f} s\n{out}")
        if not timed_out and rc != 0:
            raise Failure(f"exit {rc}\n{out}")
        if "timeout" in opts and not out.strip() and dump is None:
            raise Failure(f"printed nothing in {limit:.0f} s")
    if dump is not None:
        time.sleep(0.5)
        os.killpg(dump.pid, signal.SIGTERM)
        got, _ = dump.communicate()
        for address in opts["osc"][0].split() or ["/chor/v1/frame"]:
            if address not in got:
                raise Failure(f"no OSC message {address} arrived (oscdump saw {len(got.splitlines())} lines)\n{out}")
        out += f"\noscdump: {len(got.splitlines())} messages"
    apply_checks(annotation, out, cwd, build, env)
    return out


def make_scratch(source, build, shared):
    top = tempfile.mkdtemp(prefix="chor-docs-")
    root = os.path.join(top, "chor")
    os.mkdir(root)
    for name in ("scripts", "models", "web", "tests", "src", "docs", "blender"):
        os.symlink(os.path.join(source, name), os.path.join(root, name))
    os.symlink(build, os.path.join(root, "build"))
    # pyenv's python3 is Debian's in the repository (the one whose numpy and chor module setup.sh installs)
    os.symlink(os.path.join(source, ".python-version"), os.path.join(root, ".python-version"))
    os.symlink(shared, os.path.join(top, "shared"))
    return top, root


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--source", required=True)
    ap.add_argument("--build", required=True)
    ap.add_argument("--shared", required=True, help="the shared folder (holds data/)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch folder")
    ap.add_argument("--keep-going", action="store_true", help="run the blocks after a failure too")
    ap.add_argument("page")
    a = ap.parse_args()
    source, build, shared = (os.path.realpath(p) for p in (a.source, a.build, a.shared))
    page = os.path.join(source, a.page)
    top, root = make_scratch(source, build, shared)
    env = dict(os.environ, CHOR_MAIN_STEPS="3", CHOR_MAIN_SECONDS="8", OMP_NUM_THREADS="2")
    if os.geteuid() == 0:  # OpenMPI refuses root without these (a container's CI runs as root)
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    ran = skipped = failed = 0
    try:
        for line, tag, body, annotation in parse_blocks(open(page).read()):
            if tag not in RUN_TAGS and not (tag == "python" and {"python", "blender"} & set(options(annotation))):
                continue
            t0 = time.time()
            try:
                out = run_block(tag, body, annotation, root, env, build)
            except (Failure, OSError, ValueError, subprocess.CalledProcessError, ImportError) as e:
                first = body.strip().split("\n")[0]
                print(f"FAIL {a.page}:{line}: {first}\n{e}", file=sys.stderr)
                failed += 1
                if not a.keep_going:
                    return 1
                continue
            if out.startswith("skipped:"):
                skipped += 1
                print(f"{a.page}:{line}: {out}")
            else:
                ran += 1
                print(f"{a.page}:{line}: ok ({time.time() - t0:.1f} s)")
        if ran + skipped == 0:
            print(f"FAIL {a.page}: no shell block found", file=sys.stderr)
            return 1
        print(f"{a.page}: {ran} block(s) ran and checked, {skipped} skipped, {failed} failed")
        return 1 if failed else 0
    finally:
        if a.keep:
            print(f"scratch folder kept: {root}")
        else:
            shutil.rmtree(top, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
