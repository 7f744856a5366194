"""chor's Blender add-on, headless in Debian's Blender: it installs from the
zip scripts/blender-addon.sh builds, generates from a BVH-imported armature
through chor's Python module and through the chor program, and each resulting
action's joint positions match what chor generate writes for the same prime
and seed to 0.1 mm.

  check_addon.py SOURCE_DIR BUILD_DIR SHARED_DATA SCRATCH
Exit 77 (ctest: skipped, and said so) without Blender, unless CHOR_REQUIRE_BLENDER=1.
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np

TOLERANCE_M = 1e-4
LAST, FRAMES, VARIATIONS, SEED = 300, 60, 2, 7

source, build, data, scratch = map(pathlib.Path, sys.argv[1:5])
blender = os.environ.get("CHOR_BLENDER") or shutil.which("blender")
if not blender:
    if os.environ.get("CHOR_REQUIRE_BLENDER") == "1":
        sys.exit("CHOR_REQUIRE_BLENDER=1 but Blender is missing")
    print("Blender not found: apt-get install blender (or set CHOR_BLENDER)")
    sys.exit(77)

work = scratch / "blender-addon"
shutil.rmtree(work, ignore_errors=True)
(work / "scripts").mkdir(parents=True)
addon = work / "chor_addon.zip"
subprocess.run(["bash", source / "scripts/blender-addon.sh", addon], check=True)
bvh = data / "cmu-dance/indian/08.bvh"
model = source / "models/cmu-dance"
env = dict(os.environ, BLENDER_USER_SCRIPTS=str(work / "scripts"),  # the add-on installs here, not in ~/.config
           BLENDER_USER_CONFIG=str(work / "config"))
done = subprocess.run([blender, "-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "--python",
                       source / "tests/blender/addon_in_blender.py", "--", addon, bvh, model, str(LAST), str(FRAMES),
                       str(VARIATIONS), str(SEED), work], env=env, capture_output=True, text=True)
assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
seen = json.loads((work / "blender.json").read_text())

# chor generate on the prime the add-on sampled from the armature, the same seed.
subprocess.run([build / "chor", "generate", "--model", model, "--prime", work / "prime.json", "--frames", str(FRAMES),
                "--variations", str(VARIATIONS), "--seed", str(SEED), "--format", "npy", "-o", work / "cli", "-q"],
               check=True)
manifest = json.loads((work / "cli/generate.json").read_text())
expected = [np.load(work / "cli" / (v["name"] + ".npy")) for v in manifest["variations"]]
joints = json.loads((work / "cli" / (manifest["variations"][0]["name"] + ".json")).read_text())["skeleton"]["joints"]

worst = 0.0
for via in ("module", "cli"):
    run = seen[via]
    assert run["result"] == ["FINISHED"], (via, run["status"])
    assert "(chor %s)" % via in run["status"], run["status"]
    assert len(run["armatures"]) == VARIATIONS, (via, list(run["armatures"]))
    for (name, dance), want in zip(sorted(run["armatures"].items()), expected):
        got = np.stack([np.asarray(dance[j]) for j in joints], axis=1)  # (frames, joints, 3)
        assert got.shape == want.shape, (via, name, got.shape, want.shape)
        diff = np.linalg.norm(got - want, axis=2)
        t, j = np.unravel_index(diff.argmax(), diff.shape)
        assert diff.max() < TOLERANCE_M, "%s %s: joint %s frame %d is %.3f mm from chor generate's" % (
            via, name, joints[j], t, diff.max() * 1000)
        worst = max(worst, diff.max())
    for first, last in run["ranges"]:
        assert round(first) == seen["first_frame"], run["ranges"]
        assert abs(last - (seen["first_frame"] + (FRAMES - 1) * seen["step"])) < 0.01, run["ranges"]
print("add-on vs chor generate: %d continuations x %d frames each way, largest joint difference %.4f mm" % (
    VARIATIONS, FRAMES, worst * 1000))
