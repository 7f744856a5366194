"""What the chor module's tests share: the chor binary, the shared recordings, a scratch folder.

ctest runs pytest with CHOR_BINARY, CHOR_SHARED_DATA and CHOR_SOURCE_DIR set and the build's
python folder on PYTHONPATH (tests/CMakeLists.txt).
"""
import os
import pathlib
import subprocess

import numpy as np
import pytest

import chor

SOURCE = pathlib.Path(os.environ["CHOR_SOURCE_DIR"])
DATA = pathlib.Path(os.environ["CHOR_SHARED_DATA"])
BINARY = os.environ["CHOR_BINARY"]
INDIAN = DATA / "cmu-dance/indian/08.bvh"


def run_chor(*args):
    """chor's CLI, which must succeed; its stdout."""
    done = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def generated(folder):
    """chor generate's npy outputs in a folder, in variation order."""
    return [np.load(folder / f"{v['name']}.npy") for v in
            __import__("json").loads((folder / "generate.json").read_text())["variations"]]


@pytest.fixture(scope="session")
def solo():
    return chor.load(SOURCE / "models/cmu-dance")


@pytest.fixture(scope="session")
def duet():
    return chor.load(SOURCE / "models/salsa-duet")


@pytest.fixture(scope="session")
def indian():
    return chor.read(INDIAN)
