"""A chor corpus opens with Python's json and numpy alone, and says what it holds.

Usage: check_corpus_numpy.py CHOR_BINARY SHARED_DATA SCRATCH_DIR
Imports two shared recordings with chor, then reads the corpus back here.
"""
import json
import pathlib
import subprocess
import sys

import numpy as np

chor, data, scratch = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
corpus = scratch / "numpy-corpus"
subprocess.run([chor, "import", str(data / "cmu-dance/salsa/01.bvh"), str(data / "kinect-v2"),
                "--fps-in", "salsa=60", "-o", str(corpus), "--force", "--quiet"], check=True)

manifest = json.loads((corpus / "corpus.json").read_text())
assert manifest["format"] == "chor.corpus", manifest["format"]
joints = manifest["skeleton"]["joints"]
assert len(joints) == 25 and joints[0] == "SpineBase", joints
train = []
for clip in manifest["clips"]:
    positions = np.load(corpus / clip["positions"])
    assert positions.dtype == np.float32, positions.dtype
    assert positions.shape == (clip["frames"], 25, 3), (positions.shape, clip["frames"])
    assert np.isfinite(positions).all()
    if clip["confidence"] is not None:
        states = np.load(corpus / clip["confidence"])
        assert states.shape == (clip["frames"], 25) and states.dtype == np.uint8
        assert set(np.unique(states)) <= {0, 1, 2}
    if clip["split"] == "train":
        train.append(positions.reshape(len(positions), 75))

# The stored normalization is the mean and std of the training frames.
frames = np.concatenate(train)
norm = manifest["normalization"]
np.testing.assert_allclose(norm["mean"], frames.mean(axis=0), atol=1e-4)
np.testing.assert_allclose(norm["std"], np.maximum(frames.std(axis=0), norm["min_std"]), rtol=1e-3, atol=1e-5)
print(f"numpy read {len(manifest['clips'])} clips, {len(frames)} training frames: OK")
