"""Inside Blender's UI (under Xvfb): the chor panel after a generation, as a PNG.

  xvfb-run blender EMPTY.blend --python panel_screenshot.py -- ADDON.zip BVH MODEL OUT.png
(EMPTY.blend: a file with nothing in it, so that no splash screen covers the view.)
The add-on installs, a BVH comes in through Blender's importer, frames 1-300
prime the model, two continuations are generated (the operator, as the button
runs it), and the 3D view with the sidebar's chor tab is saved.
"""
import os
import sys

import bpy

zip_path, bvh, model, out = sys.argv[sys.argv.index("--") + 1:]
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "blender"))
import chor_blender  # noqa: E402


def view3d():
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    return win, area, next(r for r in area.regions if r.type == "WINDOW")


def setup():
    bpy.context.preferences.view.show_tooltips = False  # the pointer rests over the panel
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    bpy.ops.preferences.addon_install(filepath=zip_path)
    bpy.ops.preferences.addon_enable(module="chor_addon")
    source, _ = chor_blender.import_bvh(bvh, 0.01)
    bpy.context.view_layer.objects.active = source
    source.select_set(True)
    settings = bpy.context.scene.chor
    settings.model, settings.use_range, settings.first, settings.last = model, True, 1, 300
    settings.frames, settings.variations, settings.seed = 120, 2, 7
    win, area, region = view3d()
    with bpy.context.temp_override(window=win, area=area, region=region):
        assert bpy.ops.chor.generate() == {"FINISHED"}, settings.status
        bpy.context.scene.frame_set(360)
        bpy.ops.view3d.view_all()
        # The panel as the sidebar's chor tab draws it, held open over the view.
        bpy.ops.wm.call_panel(name="CHOR_PT_panel", keep_open=True)
    bpy.app.timers.register(shoot, first_interval=1.5)


def shoot():
    win, area, _ = view3d()
    with bpy.context.temp_override(window=win, area=area):
        bpy.ops.screen.screenshot(filepath=out)
    bpy.ops.wm.quit_blender()


bpy.app.timers.register(setup, first_interval=1)
