#!/usr/bin/env bash
# Builds chor's Blender add-on as a zip Blender installs (Edit > Preferences >
# Add-ons > Install...): blender/chor_addon with this checkout as its default
# chor folder (its build/python module, or build/chor).
#   scripts/blender-addon.sh [OUT.zip]      default: build/chor_addon.zip
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-"$root/build/chor_addon.zip"}
mkdir -p "$(dirname "$out")"
/usr/bin/python3 - "$root" "$out" <<'PY'
import os, sys, tempfile, zipfile
root, out = sys.argv[1], sys.argv[2]
source = os.path.join(root, "blender", "chor_addon")
fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(out)), suffix=".zip")
os.close(fd)
with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
    for name in sorted(os.listdir(source)):
        if name.endswith(".py"):
            z.write(os.path.join(source, name), "chor_addon/" + name)
    z.writestr("chor_addon/_defaults.py", "# The chor folder this zip was built from.\nCHOR_ROOT = %r\n" % root)
os.replace(tmp, out)  # atomically: a zip named OUT is whole
print("wrote %s (chor folder %s)" % (out, root))
PY
