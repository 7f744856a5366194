"""Helpers for chor's scripts that run inside Blender (blender -b --python).

Blender's BVH importer, as Debian 12 ships it (Blender 3.4.1), opens the file
with mode 'rU', which its Python 3.11 rejects (ValueError: invalid mode), so
open() is wrapped to drop the 'U' while it runs. It keys the file's frame t
(from 0) at Blender frame frame_start + t.
"""
import builtins
import contextlib
import sys

import bpy

# BVH's axes as Blender's BVH and FBX tools name them: Y up, -Z forward.
BVH_FORWARD, BVH_UP = "-Z", "Y"


def script_args():
    """The arguments after '--' on Blender's command line."""
    return sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []


def empty_scene():
    """Removes the factory scene's cube, camera and light."""
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)


@contextlib.contextmanager
def open_without_universal_newlines():
    """open() with 'U' dropped from the mode (Python 3.11 refuses 'rU')."""
    real_open = builtins.open

    def patched(file, mode="r", *args, **kwargs):
        return real_open(file, mode.replace("U", ""), *args, **kwargs)

    builtins.open = patched
    try:
        yield
    finally:
        builtins.open = real_open


def import_bvh(path, metres_per_unit):
    """Imports a BVH as an armature in metres, Z up; returns the armature and
    its number of keyed frames (from frame 1)."""
    with open_without_universal_newlines():
        result = bpy.ops.import_anim.bvh(
            filepath=path, global_scale=metres_per_unit, frame_start=1, rotate_mode="NATIVE",
            axis_forward=BVH_FORWARD, axis_up=BVH_UP, use_fps_scale=False,
            update_scene_fps=True, update_scene_duration=True)
    if result != {"FINISHED"}:
        raise RuntimeError("Blender's BVH importer failed on %s" % path)
    armature = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    start, end = armature.animation_data.action.frame_range
    return armature, int(round(end - start)) + 1
