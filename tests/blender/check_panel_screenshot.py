"""The add-on's panel after a generation, in Blender's own UI under Xvfb: the
screenshot docs/guide/blender.md shows (docs/images/blender-panel.png is a copy
of the one this writes to SCRATCH/blender-panel/panel.png).

  check_panel_screenshot.py SOURCE_DIR SHARED_DATA SCRATCH
Exit 77 (ctest: skipped, and said so) without Blender or xvfb-run, unless CHOR_REQUIRE_BLENDER=1.
"""
import json
import os
import pathlib
import shutil
import struct
import subprocess
import sys

source, data, scratch = map(pathlib.Path, sys.argv[1:4])
blender = os.environ.get("CHOR_BLENDER") or shutil.which("blender")
xvfb = shutil.which("xvfb-run")
if not blender or not xvfb:
    missing = "Blender" if not blender else "xvfb-run"
    if os.environ.get("CHOR_REQUIRE_BLENDER") == "1":
        sys.exit("CHOR_REQUIRE_BLENDER=1 but %s is missing (apt-get install blender xvfb xauth)" % missing)
    print("%s not found: apt-get install blender xvfb xauth" % missing)
    sys.exit(77)

work = scratch / "blender-panel"
shutil.rmtree(work, ignore_errors=True)
work.mkdir(parents=True)
addon, empty, png = work / "chor_addon.zip", work / "empty.blend", work / "panel.png"
subprocess.run(["bash", source / "scripts/blender-addon.sh", addon], check=True)
# Blender's preferences and add-ons here, not in ~/.config (the UI saves its preferences on quitting).
env = dict(os.environ, BLENDER_USER_SCRIPTS=str(work / "scripts"), BLENDER_USER_CONFIG=str(work / "config"))
subprocess.run([blender, "-b", "--factory-startup", "--python-expr",
                "import bpy; bpy.ops.wm.save_as_mainfile(filepath=%r)" % str(empty)], env=env, check=True,
               capture_output=True)
done = subprocess.run([xvfb, "-a", "-s", "-screen 0 1280x800x24", blender, empty, "-noaudio", "--python-exit-code", "1",
                       "--python", source / "tests/blender/panel_screenshot.py", "--", addon,
                       data / "cmu-dance/indian/08.bvh", source / "models/cmu-dance", png],
                      env=env, capture_output=True, text=True, timeout=240)
assert done.returncode == 0 and png.exists(), done.stdout[-3000:] + done.stderr[-3000:]
header = png.read_bytes()[:24]
assert header[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
width, height = struct.unpack(">II", header[16:24])
assert (width, height) == (1280, 800), (width, height)
ui = json.loads(pathlib.Path(str(png) + ".json").read_text())
print("wrote %s (%d x %d, %d kB); while chor generated, the UI's timer ticked %d times and saw the progress bar at %s" % (
    png, width, height, png.stat().st_size // 1024, ui["ui_ticks_while_generating"],
    ", ".join("%.2f" % p for p in ui["progress_seen"])))
