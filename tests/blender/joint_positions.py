"""Every bone's head and tail in world space, every keyed frame, as Blender
sees a BVH or FBX file after importing it with its own importer.

  blender -b --factory-startup --python joint_positions.py -- FILE METRES_PER_UNIT OUT.json

Writes {"first_frame": F, "frames": N, "heads": {bone: [[x, y, z], ...]},
"tails": {...}} in metres, Y up (Blender's Z-up world turned back to BVH's
axes), for Blender frames F .. F + N - 1.
"""
import json
import os
import sys

import bpy
from bpy_extras.io_utils import axis_conversion

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "blender"))
import chor_blender  # noqa: E402


def import_file(path, metres_per_unit):
    """The armature, its first keyed frame and its number of frames."""
    if path.lower().endswith(".bvh"):
        armature, frames = chor_blender.import_bvh(path, metres_per_unit)
        return armature, 1, frames
    if bpy.ops.import_scene.fbx(filepath=path, use_anim=True) != {"FINISHED"}:
        raise RuntimeError("Blender's FBX importer failed on %s" % path)
    armature = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    start, end = armature.animation_data.action.frame_range
    return armature, int(round(start)), int(round(end - start)) + 1


def positions(armature, first, frames):
    # Blender's world (Z up) back to BVH's axes (Y up, -Z forward).
    to_bvh = axis_conversion(from_forward=chor_blender.BVH_FORWARD, from_up=chor_blender.BVH_UP).to_4x4().inverted()
    heads = {b.name: [] for b in armature.pose.bones}
    tails = {b.name: [] for b in armature.pose.bones}
    for f in range(first, first + frames):
        bpy.context.scene.frame_set(f)
        world = to_bvh @ armature.matrix_world
        for b in armature.pose.bones:
            heads[b.name].append(list(world @ b.head))
            tails[b.name].append(list(world @ b.tail))
    return {"first_frame": first, "frames": frames, "heads": heads, "tails": tails}


def main():
    path, metres_per_unit, out = chor_blender.script_args()
    chor_blender.empty_scene()
    armature, first, frames = import_file(path, float(metres_per_unit))
    with open(out, "w") as f:
        json.dump(positions(armature, first, frames), f)


main()
