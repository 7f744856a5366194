#!/usr/bin/env python3
"""The docs runner fails a block that fails or whose outcome is not what its annotation says, names the
page and the line, and leaves text blocks alone.   test_runner.py SOURCE BUILD SHARED"""
import os
import shutil
import subprocess
import sys
import tempfile

source, build, shared = sys.argv[1:4]
runner = os.path.join(os.path.dirname(os.path.abspath(__file__)), "run_docs.py")


def run(page_text):
    with tempfile.TemporaryDirectory() as folder:
        page = os.path.join(folder, "page.md")
        open(page, "w").write(page_text)
        r = subprocess.run([sys.executable, runner, "--source", source, "--build", build, "--shared", shared, page],
                           capture_output=True, text=True)
        return r.returncode, r.stdout + r.stderr


cases = [  # (page, expected exit, text the output must hold)
    ("```sh\necho hello > out.txt\n```\n", 0, "1 block(s) ran"),
    ("<!-- docs-test: files out.txt; output hel+o -->\n```sh\necho hello | tee out.txt\n```\n", 0, "ok"),
    ("```text\nfalse\n```\n\n```sh\ntrue\n```\n", 0, "1 block(s) ran"),
    ("\n```sh\ntrue\n```\n\n```bash\nexit 3\n```\n", 1, "page.md:6: exit 3"),
    ("<!-- docs-test: files never-written.npy -->\n```sh\necho hi\n```\n", 1, "never-written.npy is missing"),
    ("<!-- docs-test: output goodbye -->\n```\necho hello\n```\n", 1, "does not match /goodbye/"),
    ("<!-- docs-test: files a.npy -->\n```sh\necho not-numpy > a.npy\n```\n", 1, "FAIL"),
    ("<!-- docs-test: files s.bvh -->\n```sh\necho HIERARCHY > s.bvh\n```\n", 1, "chor info s.bvh failed"),
    ("```sh\nls build/chor ../shared/data scripts/main-job.sh models/cmu-dance\n```\n", 0, "ok"),
    ("```sh\nbuild/chor train x --steps 3000 --frames 18000 || echo \"$BASH_COMMAND\"; echo --steps 3000\n```\n"
     "<!-- docs-test: output --steps 30$ -->\n```sh\necho --steps 3000\n```\n", 0, "2 block(s) ran"),
    ("```json\n{}\n```\n", 1, "no shell block"),
]
if shutil.which("blender") or os.environ.get("CHOR_REQUIRE_BLENDER") == "1":  # else said below, not hidden
    cases += [
        ("<!-- docs-test: blender; output version [0-9]+[.] -->\n```python\nimport bpy\nprint('version', bpy.app.version_string)\n```\n",
         0, "1 block(s) ran"),
        ("<!-- docs-test: blender -->\n```python\nimport bpy\nraise RuntimeError('no armature')\n```\n", 1,
         "RuntimeError: no armature"),
        ("```python\nraise SystemExit(3)\n```\n\n```sh\ntrue\n```\n", 0, "1 block(s) ran"),
    ]
else:
    print("the blender-block cases did not run: no Blender here (CHOR_REQUIRE_BLENDER=1 makes that a failure)")
failed = 0
for page, want_rc, want_text in cases:
    rc, out = run(page)
    if rc != want_rc or want_text not in out:
        failed += 1
        print(f"case {page!r}: exit {rc} (expected {want_rc}), output lacks {want_text!r}:\n{out}")
print(f"{len(cases) - failed} of {len(cases)} cases as expected")
sys.exit(1 if failed else 0)
