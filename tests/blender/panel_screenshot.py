"""Inside Blender's UI (under Xvfb): the chor panel after a generation, as a PNG.

  xvfb-run blender EMPTY.blend --python panel_screenshot.py -- ADDON.zip BVH MODEL OUT.png
(EMPTY.blend: a file with nothing in it, so that no splash screen covers the view.)
The add-on installs, a BVH comes in through Blender's importer, frames 1-300
prime the model, four continuations are generated as the button runs them
(chor on a thread, the operator modal; the UI's own timer must tick meanwhile,
OUT.png.json says how often), and the 3D view with the chor panel is saved.
"""
import json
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
    settings.frames, settings.variations, settings.seed = 3000, 4, 7
    settings.onto = "COPY"  # the default: copies of the armature
    win, area, region = view3d()
    with bpy.context.temp_override(window=win, area=area, region=region):
        # As the button runs it: chor on a thread, the operator modal on a timer.
        assert bpy.ops.chor.generate("INVOKE_DEFAULT") == {"RUNNING_MODAL"}, settings.status
    bpy.app.timers.register(failing_fast(wait), first_interval=0.02)


ticks, started, midway = 0, None, []


def wait():
    """The UI's own timer, ticking while chor generates: the interface stays live."""
    global ticks, started
    import time
    settings = bpy.context.scene.chor
    if settings.status == "generating...":
        started = started or time.perf_counter()
        ticks += 1
        if 0 < settings.progress < 1:
            midway.append(settings.progress)  # the panel's bar moving while chor generates
        return 0.02
    seconds = time.perf_counter() - started
    assert "4 continuation(s) from frame 301 (chor module)" in settings.status, settings.status
    assert settings.fit.startswith("bones slide "), settings.fit  # the copies: how their bones moved
    with open(out + ".json", "w") as f:
        json.dump({"ui_ticks_while_generating": ticks, "seconds": seconds, "progress_seen": midway,
                   "status": settings.status}, f)
    assert ticks >= 2 and midway, "the UI's timer ran %d times in the %.2f s chor generated, seeing progress %s" % (
        ticks, seconds, midway)
    win, area, region = view3d()
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.context.scene.frame_set(400)
        bpy.ops.view3d.view_all()
        # The panel as the sidebar's chor tab draws it, held open over the view.
        bpy.ops.wm.call_panel(name="CHOR_PT_panel", keep_open=True)
    bpy.app.timers.register(failing_fast(shoot), first_interval=1.5)
    return None


def shoot():
    win, area, _ = view3d()
    with bpy.context.temp_override(window=win, area=area):
        bpy.ops.screen.screenshot(filepath=out)
    bpy.ops.wm.quit_blender()


def failing_fast(step):
    """A timer's step that quits Blender with exit 1 if it raises (a timer's error is only logged)."""
    def run():
        try:
            return step()
        except BaseException:
            import traceback
            traceback.print_exc()
            sys.stdout.flush()
            os._exit(1)
    return run


bpy.app.timers.register(failing_fast(setup), first_interval=1)
