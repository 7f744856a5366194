"""chor's Blender add-on, headless in Debian's Blender: it installs from the
zip scripts/blender-addon.sh builds, generates from a BVH-imported armature
through chor's Python module and through the chor program, and each resulting
action's joint positions match what chor generate writes for the same prime
and seed to 0.1 mm; so do the partners a partner model dances for that
armature (through the module).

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
model, duet = source / "models/cmu-dance", source / "models/salsa-duet"
env = dict(os.environ, BLENDER_USER_SCRIPTS=str(work / "scripts"),  # the add-on installs here, not in ~/.config
           BLENDER_USER_CONFIG=str(work / "config"))
done = subprocess.run([blender, "-b", "--factory-startup", "-noaudio", "--python-exit-code", "1", "--python",
                       source / "tests/blender/addon_in_blender.py", "--", addon, bvh, model, duet, str(LAST), str(FRAMES),
                       str(VARIATIONS), str(SEED), work], env=env, capture_output=True, text=True)
assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
seen = json.loads((work / "blender.json").read_text())



def chor_generate(folder, *phrase):
    """chor generate on the prime the add-on sampled from the armature, the same seed: each variation and its joints."""
    subprocess.run([build / "chor", "generate", *map(str, phrase), "--variations", str(VARIATIONS), "--seed",
                    str(SEED), "--format", "npy", "-o", folder, "-q"], check=True)
    manifest = json.loads((folder / "generate.json").read_text())
    first = manifest["variations"][0]["name"]
    joints = json.loads((folder / (first + ".json")).read_text())["skeleton"]["joints"]
    return [np.load(folder / (v["name"] + ".npy")) for v in manifest["variations"]], joints


def largest_difference(via, run, expected, joints, first_frame, danced_from=0):
    """The largest joint distance between Blender's keyed armatures and chor generate's clips from frame
    danced_from on, checked < 0.1 mm."""
    assert run["result"] == ["FINISHED"], (via, run["status"])
    assert len(run["armatures"]) == VARIATIONS, (via, list(run["armatures"]))
    worst = 0.0
    for (name, dance), want in zip(sorted(run["armatures"].items()), expected):
        got = np.stack([np.asarray(dance[j]) for j in joints], axis=1)  # (frames, joints, 3)
        assert got.shape == want.shape, (via, name, got.shape, want.shape)
        diff = np.linalg.norm(got - want, axis=2)[danced_from:]
        t, j = np.unravel_index(diff.argmax(), diff.shape)
        assert diff.max() < TOLERANCE_M, "%s %s: joint %s frame %d is %.3f mm from chor generate's" % (
            via, name, joints[j], t + danced_from, diff.max() * 1000)
        worst = max(worst, diff.max())
    for first, _ in run["ranges"]:
        assert round(first) == first_frame, (via, run["ranges"])
    return worst


prime = work / "prime.json"
solo, joints = chor_generate(work / "cli", "--model", model, "--prime", prime, "--frames", FRAMES)
joints_solo = joints
worst = {}
for via in ("module", "cli"):
    assert "(chor %s)" % via in seen[via]["status"], seen[via]["status"]
    worst[via] = largest_difference(via, seen[via], solo, joints, seen["first_frame"])
    assert all(len(dance[joints[0]]) == FRAMES for dance in seen[via]["armatures"].values())
partners, joints = chor_generate(work / "partners", "--model", duet, "--partner-of", prime)
assert "partner(s) from frame 1" in seen["partner"]["status"], seen["partner"]["status"]
# A partner's first second is its start, the leader's own frames turned to face it, not danced: a BVH
# holds one body, and that start's bones stretch where the leader's first frames do (a CMU take's
# T-pose blended into its dance by the resampling), so only the danced frames are the BVH's exactly.
worst["partner"] = largest_difference("partner", seen["partner"], partners, joints, 1, danced_from=30)
# On copies of the armature: each Kinect joint as chor's map places it on the copy's bones (one bone's head or
# end, or the mid point of two: the eyes, the collars), where chor's dance has it.
copy = seen["copy"]
assert copy["result"] == ["FINISHED"] and "(chor module)" in copy["status"], copy["status"]
assert copy["bones"] == [seen["source_bones"]] * VARIATIONS, (copy["bones"], seen["source_bones"])
index = {j: i for i, j in enumerate(joints_solo)}
per_joint = {}
for (name, placed), want in zip(sorted(copy["armatures"].items()), solo):
    assert len(placed) == len(joints_solo), sorted(placed)  # chor's map places all 25 on a CMU armature
    for kinect, track in placed.items():
        d = np.linalg.norm(np.asarray(track) - want[:, index[kinect]], axis=1).max()
        per_joint[kinect] = max(per_joint.get(kinect, 0), d)
print("on a copy of the armature, per joint (mm): " +
      ", ".join("%s %.4f" % (k, v * 1000) for k, v in sorted(per_joint.items(), key=lambda kv: -kv[1])))
# Every one lies where chor's dance has it: a bone slides (or an end stretches) where chor's body keeps its
# own length between two of them (neck to shoulder, hand to tip).
for kinect, d in per_joint.items():
    assert d < TOLERANCE_M, "on a copy: %s is %.3f mm from chor generate's" % (kinect, d * 1000)
assert copy["fit"].startswith("bones slide "), copy["fit"]
print("on a copy: " + copy["fit"])
print("add-on vs chor generate, largest joint difference: " +
      ", ".join("%s %.4f mm" % (via, w * 1000) for via, w in worst.items()))
