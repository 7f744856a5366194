"""An armature's joints as chor reads a rig, and chor's dance back as an armature.

chor's frames are metres, Y up (BVH's axes); Blender's world is Z up. A pose
bone's head is its joint; a bone without children also gives its tail as an
end joint named BONE_End (as chor names a BVH's End Site), which chor's joint
conventions look for (hand and foot tips).
"""
import bpy
from bpy_extras.io_utils import axis_conversion
from mathutils import Vector  # noqa: F401  (the add-on builds its points with it)

# BVH's axes as Blender's BVH importer names them: Y up, -Z forward.
BVH_FORWARD, BVH_UP = "-Z", "Y"


def to_chor_axes():
    """Blender's world (Z up) to chor's (Y up, -Z forward)."""
    return axis_conversion(from_forward=BVH_FORWARD, from_up=BVH_UP).to_4x4().inverted()


def skeleton_of(armature):
    """(names, parents, bones): each pose bone's head, then the tails of bones without children."""
    bones = list(armature.pose.bones)
    index = {b.name: i for i, b in enumerate(bones)}
    names = [b.name for b in bones]
    parents = [index[b.parent.name] if b.parent else -1 for b in bones]
    joints = [(b, "head") for b in bones]
    for i, b in enumerate(bones):
        if not b.children:
            names.append(b.name + "_End")
            parents.append(i)
            joints.append((b, "tail"))
    return names, parents, joints


def frame_rate(scene):
    return scene.render.fps / scene.render.fps_base


def sample_positions(scene, armature, first, last):
    """Every joint's position, frames first..last of the scene, as a list of
    frames of [x, y, z] in metres, Y up (the scene's unit scale applied)."""
    names, parents, joints = skeleton_of(armature)
    axes = to_chor_axes()
    metres = scene.unit_settings.scale_length
    frames = []
    current = scene.frame_current
    for f in range(first, last + 1):
        scene.frame_set(f)
        world = axes @ armature.matrix_world
        frames.append([list((world @ getattr(b, end)) * metres) for b, end in joints])
    scene.frame_set(current)
    return names, parents, frames


def action_range(armature, scene):
    """The frames the armature's current action keys, or the scene's range without one."""
    data = armature.animation_data
    if data and data.action:
        start, end = data.action.frame_range
        return int(round(start)), int(round(end))
    return scene.frame_start, scene.frame_end


def import_bvh(path, frame_start, metres_per_unit=0.01):
    """chor's BVH as a new armature keyed from frame_start by Blender's own
    importer, its frames spread over the scene's rate (a 30 fps BVH in a
    120 fps scene: a key every 4 frames); returns the armature."""
    import builtins
    real_open = builtins.open

    def without_universal_newlines(file, mode="r", *args, **kwargs):
        # Debian 12's Blender 3.4 importer opens with 'rU', which its Python 3.11 refuses.
        return real_open(file, mode.replace("U", ""), *args, **kwargs)

    before = set(bpy.data.objects)
    builtins.open = without_universal_newlines
    try:
        result = bpy.ops.import_anim.bvh(
            filepath=path, global_scale=metres_per_unit / bpy.context.scene.unit_settings.scale_length,
            frame_start=frame_start, rotate_mode="NATIVE", axis_forward=BVH_FORWARD, axis_up=BVH_UP,
            use_fps_scale=True, update_scene_fps=False, update_scene_duration=False)
    finally:
        builtins.open = real_open
    if result != {"FINISHED"}:
        raise RuntimeError("Blender's BVH importer failed on %s" % path)
    return next(o for o in bpy.data.objects if o not in before and o.type == "ARMATURE")
