"""Inside Blender (blender -b --factory-startup --python addon_in_blender.py -- ARGS):
installs chor's add-on from its zip, imports a BVH with Blender's importer,
primes the model with frames 1..LAST of that armature and generates, first
through chor's Python module, then through the chor program; writes what it
saw as JSON for check_addon.py.

  ARGS: ADDON.zip BVH MODEL PARTNER_MODEL LAST FRAMES VARIATIONS SEED OUT_DIR
(and with PARTNER_MODEL, partners for that armature through the module).
OUT_DIR/prime.json + prime.npy: the prime as the add-on sampled it (a chor clip);
OUT_DIR/blender.json: {"fps", "module": {...}, "cli": {...}}, each
"partner": {...}, each {"result", "status", "ranges", "armatures": {name: {joint: [[x, y, z] per key]}}}.
"""
import json
import os
import sys

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
zip_path, bvh, model, partner_model, last, frames, variations, seed, out = args
last, frames, variations, seed = int(last), int(frames), int(variations), int(seed)

for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj, do_unlink=True)
assert bpy.ops.preferences.addon_install(filepath=zip_path) == {"FINISHED"}, "the add-on did not install"
assert bpy.ops.preferences.addon_enable(module="chor_addon") == {"FINISHED"}, "the add-on did not enable"
import chor_addon  # noqa: E402  (installed now)
from chor_addon import armature as rig, retarget, runner  # noqa: E402

# A BVH as an animator brings it in: Blender's importer, centimetres to metres, the scene at the file's rate
# (scripts/blender/chor_blender.py, as the other Blender tests import).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "blender"))
import chor_blender  # noqa: E402
source, _ = chor_blender.import_bvh(bvh, 0.01)
scene = bpy.context.scene
bpy.context.view_layer.objects.active = source
source.select_set(True)

settings = scene.chor
settings.model = model
settings.use_range, settings.first, settings.last = True, 1, last
settings.frames, settings.variations, settings.seed = frames, variations, seed

names, parents, positions = rig.sample_positions(scene, source, 1, last)
runner.write_prime_clip(out, "prime", names, parents, positions, rig.frame_rate(scene))
step = scene.render.fps / scene.render.fps_base / 30  # the model's rate: a key every `step` scene frames


def dances(made, first):
    """Each new armature's joints at its keys: from scene frame first, `step` apart, to its action's end."""
    axes = rig.to_chor_axes()
    seen = {}
    for arm in made:
        joints = {b.name: [] for b in arm.pose.bones}
        for k in range(round((arm.animation_data.action.frame_range[1] - first) / step) + 1):
            scene.frame_set(round(first + k * step))
            world = axes @ arm.matrix_world
            for b in arm.pose.bones:
                joints[b.name].append(list(world @ b.head))
        seen[arm.name] = joints
    return seen


def copies(made, first):
    """Each copy's Kinect joints as chor's map places them on its bones (a bone's head or end, or a blend of
    several), at its keys: {copy: {kinect joint: [[x, y, z]]}}."""
    import chor
    from mathutils import Vector
    placed = retarget.joint_sources(chor.kinect25_map(chor.Skeleton(names, parents)), names)
    axes = rig.to_chor_axes()
    seen = {}
    for arm in made:
        joints = {kinect: [] for kinect in placed}
        for k in range(round((arm.animation_data.action.frame_range[1] - first) / step) + 1):
            scene.frame_set(round(first + k * step))
            world = axes @ arm.matrix_world
            for kinect, sources in placed.items():
                at = Vector((0, 0, 0))
                for joint, weight in sources:
                    bone = arm.pose.bones[joint[:-4] if joint.endswith("_End") else joint]
                    at += weight * (bone.tail if joint.endswith("_End") else bone.head)
                joints[kinect].append(list(world @ at))
        seen[arm.name] = joints
    return seen


def generate(model_dir, use_module, first, onto="MODEL"):
    settings.model, settings.onto = model_dir, onto
    bpy.context.preferences.addons["chor_addon"].preferences.use_module = use_module
    before = set(bpy.data.objects)
    result = bpy.ops.chor.generate()
    made = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"]
    ranges = [list(o.animation_data.action.frame_range) for o in made]
    return {"result": sorted(result), "status": settings.status, "fit": settings.fit, "ranges": ranges,
            "armatures": (copies if onto == "COPY" else dances)(made, first),
            "bones": [len(o.pose.bones) for o in made]}


report = {"fps": rig.frame_rate(scene), "step": step, "first_frame": last + 1}
report["module"] = generate(model, True, last + 1)
report["cli"] = generate(model, False, last + 1)
report["partner"] = generate(partner_model, True, 1)  # a partner is as long as its leader, from its first frame
report["copy"] = generate(model, True, last + 1, onto="COPY")
report["source_bones"] = len(source.pose.bones)
with open(os.path.join(out, "blender.json"), "w") as f:
    json.dump(report, f)
