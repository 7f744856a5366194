"""BVH to FBX with Blender's own importer and exporter (scripts/bvh-to-fbx.sh).

  blender -b --factory-startup --python bvh_to_fbx.py -- IN.bvh OUT.fbx METRES_PER_UNIT

The FBX holds one armature, in metres, its animation baked on every frame of
the BVH (none simplified away; frame t at time t x Frame Time), with a leaf
bone at each end site.
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import chor_blender  # noqa: E402


def start_at_frame_zero(armature):
    """Moves the keys from frames 1..N to 0..N-1: the FBX exporter writes a key
    at frame f at time f / fps, and BVH frame 0 belongs at time 0 (importers
    elsewhere read it there; Blender's own FBX importer puts time 0 at frame 1,
    where its BVH importer put it)."""
    for curve in armature.animation_data.action.fcurves:
        for key in curve.keyframe_points:
            for point in (key.co, key.handle_left, key.handle_right):
                point.x -= 1


def export_fbx(armature, frames, path):
    scene = bpy.context.scene
    # The factory scene runs to frame 250; the importer only ever lengthens it.
    scene.frame_start, scene.frame_end = 0, frames - 1
    bpy.ops.object.select_all(action="DESELECT")
    armature.select_set(True)
    bpy.context.view_layer.objects.active = armature
    result = bpy.ops.export_scene.fbx(
        filepath=path, use_selection=True, object_types={"ARMATURE"},
        axis_forward=chor_blender.BVH_FORWARD, axis_up=chor_blender.BVH_UP,
        global_scale=1.0, apply_unit_scale=True, apply_scale_options="FBX_SCALE_NONE",
        add_leaf_bones=True,  # FBX keeps no bone tails: the end sites become bones
        bake_anim=True, bake_anim_use_all_bones=True, bake_anim_use_nla_strips=False,
        bake_anim_use_all_actions=False, bake_anim_force_startend_keying=True,
        bake_anim_step=1.0, bake_anim_simplify_factor=0.0)
    if result != {"FINISHED"}:
        raise RuntimeError("Blender's FBX exporter failed on %s" % path)


def main():
    bvh, fbx, metres_per_unit = chor_blender.script_args()
    chor_blender.empty_scene()
    armature, frames = chor_blender.import_bvh(bvh, float(metres_per_unit))
    start_at_frame_zero(armature)
    export_fbx(armature, frames, fbx)
    print("bvh_to_fbx: wrote %s (%d frames)" % (fbx, frames))


main()
