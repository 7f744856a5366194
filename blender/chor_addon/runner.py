"""chor's generation for the add-on: through the Python module where Blender's
Python can import it (Debian's Blender runs Debian's python3, which chor's
module is built for), else through the chor program. Either way each
continuation is written as a BVH file chor's writer makes, which the add-on
imports with Blender's own importer. No bpy here: a job runs on a thread.
"""
import json
import os
import subprocess
import sys
import threading


def chor_module(root):
    """chor's module from ROOT/build/python, or None where this Python cannot load it."""
    path = os.path.join(root, "build", "python")
    if path not in sys.path:
        sys.path.insert(0, path)
    try:
        import chor
        return chor
    except ImportError:
        return None


def model_kind(model_dir):
    """solo, partner or vocabulary, from the run's config.json (ValueError naming the file if unreadable)."""
    config = os.path.join(model_dir, "config.json")
    try:
        with open(config) as f:
            return json.load(f).get("kind", "solo")
    except (OSError, ValueError) as e:
        raise ValueError("%s: not a chor run folder (%s)" % (config, e)) from e


def write_prime_clip(folder, name, names, parents, frames, fps):
    """The prime as a chor clip (NAME.json + NAME.npy, docs/ARCHITECTURE.md) for the chor program."""
    import numpy as np
    np.save(os.path.join(folder, name + ".npy"), np.asarray(frames, dtype=np.float32))
    clip = {"format": "chor.clip", "version": 1, "name": name, "fps": fps, "frames": len(frames), "units": "m",
            "up": "y", "skeleton": {"joints": names, "parents": parents, "rest_offsets": None},
            "positions": name + ".npy", "confidence": None,
            "source": {"path": "blender", "format": "npy", "fps": fps, "declared_fps": fps}}
    with open(os.path.join(folder, name + ".json"), "w") as f:
        json.dump(clip, f)
    return os.path.join(folder, name + ".json")


class Job:
    """One generation: the prime (joint names, parents, frames of positions in
    metres Y up, its rate) and the model's settings in; BVH files out. run()
    blocks; start() runs it on a thread while the UI polls progress and done."""

    def __init__(self, root, model_dir, prime, frames, variations, seed, folder, use_module=True):
        self.root, self.model_dir, self.prime = root, model_dir, prime
        self.frames, self.variations, self.seed, self.folder = frames, variations, seed, folder
        self.use_module = use_module
        self.kind = model_kind(model_dir)
        self.progress = 0.0  # 0-1
        self.error = None
        self.bvh_files = []
        self.dances = None      # through the module: each result's positions (frames, joints, 3), metres, Y up
        self.kinect_joints = None
        self.model_fps = None
        self.mapping = None     # chor.kinect25_map of the prime's skeleton
        self.via = None  # "module" or "cli"
        self.done = threading.Event()

    def start(self):
        threading.Thread(target=self._run_catching, daemon=True).start()

    def run(self):
        self._run_catching()
        if self.error:
            raise RuntimeError(self.error)
        return self.bvh_files

    def _run_catching(self):
        try:
            chor = chor_module(self.root) if self.use_module else None
            self.bvh_files = self._with_module(chor) if chor else self._with_cli()
        except Exception as e:  # reported to the artist; the UI thread reads it
            self.error = str(e)
        finally:
            self.done.set()

    def _with_module(self, chor):
        import numpy as np
        self.via = "module"
        names, parents, frames, fps, name = self.prime
        clip = chor.Clip(np.asarray(frames, dtype=np.float32), chor.Skeleton(names, parents), fps, name)
        model = chor.load(self.model_dir)

        def told(done, total):
            self.progress = done / max(total, 1)

        if self.kind == "partner":
            dance = model.partner_of(clip, self.variations, self.seed, progress=told)
        else:
            dance = model.generate(clip, self.frames, self.variations, self.seed, progress=told)
        dances = dance if self.variations > 1 else [dance]
        self.dances, self.kinect_joints, self.model_fps = list(dances), model.skeleton.joints, model.fps
        if model.skeleton_name == "kinect25":
            self.mapping = chor.kinect25_map(clip.skeleton)
        files = []
        for k, positions in enumerate(dances):
            path = os.path.join(self.folder, "%s-%s%d.bvh" % (name, "partner" if self.kind == "partner" else "var",
                                                              k + 1))
            chor.write(path, chor.Clip(positions, model.skeleton, model.fps, name))
            files.append(path)
        return files

    def _with_cli(self):
        self.via = "cli"
        names, parents, frames, fps, name = self.prime
        prime = write_prime_clip(self.folder, name, names, parents, frames, fps)
        binary = os.path.join(self.root, "build", "chor")
        out = os.path.join(self.folder, "out")
        phrase = ["--partner-of", prime] if self.kind == "partner" else ["--prime", prime, "--frames", str(self.frames)]
        done = subprocess.run([binary, "generate", "--model", self.model_dir, *phrase, "--variations",
                               str(self.variations), "--seed", str(self.seed), "--format", "bvh", "-o", out, "-q"],
                              capture_output=True, text=True)
        if done.returncode != 0:
            raise RuntimeError(done.stderr.strip() or "chor generate failed (exit %d)" % done.returncode)
        with open(os.path.join(out, "generate.json")) as f:
            manifest = json.load(f)
        self.progress = 1.0
        return [os.path.join(out, v["name"] + ".bvh") for v in manifest["variations"]]
