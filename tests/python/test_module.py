"""import chor's files, models and errors: what a notebook meets first."""
import json
import re

import numpy as np
import pytest

import chor
from conftest import DATA, INDIAN, SOURCE, run_chor


def test_a_model_says_what_it_is(solo, duet):
    assert solo.kind == "solo" and duet.kind == "partner"
    assert solo.fps == 30 and solo.skeleton_name == "kinect25" and solo.skeleton == chor.kinect25
    assert solo.skeleton.joints[0] == "SpineBase" and solo.skeleton.parents[0] == -1 and len(solo.skeleton) == 25
    assert solo.config["format"] == "chor.run" and solo.checkpoint in ("best", "latest") and solo.step > 0
    assert solo.coordinates == "grounded"


def test_a_file_reads_as_chor_reads_it(indian, tmp_path):
    assert indian.fps == pytest.approx(120, abs=1e-3) and indian.source["format"] == "bvh" and indian.name == "08"
    assert indian.skeleton.joints[0] == "hip" and len(indian) > 1000
    # stood on the floor as chor import stands it, unless keep_height
    raised = chor.read(INDIAN, keep_height=True)
    shift = indian.source["floor_shift_m"]
    assert np.allclose(raised.positions[:, :, 1] + shift, indian.positions[:, :, 1], atol=1e-5)
    assert len(chor.read(INDIAN, fps_in=60)) == len(indian) and chor.read(INDIAN, fps_in=60).fps == 60
    assert indian[10:20].positions.shape == (10, len(indian.skeleton), 3)
    assert np.array_equal(indian[10:20].positions, indian.positions[10:20])
    assert len(indian.resample(30)) == pytest.approx(len(indian) / 4, abs=1)


def test_what_write_writes_reads_back(solo, indian, tmp_path):
    dance = chor.Clip(solo.generate(indian[:300], 30), solo.skeleton, solo.fps, name="dance")
    chor.write(tmp_path / "dance.npy", dance)
    back = chor.read(tmp_path / "dance.json")
    assert np.array_equal(back.positions, dance.positions) and back.skeleton == dance.skeleton
    assert np.array_equal(np.load(tmp_path / "dance.npy"), dance.positions)
    chor.write(tmp_path / "dance.bvh", dance)
    bvh = chor.read(tmp_path / "dance.bvh", keep_height=True)
    assert len(bvh) == 30 and bvh.fps == 30
    assert np.abs(bvh.positions[:, 0] - dance.positions[:, 0]).max() < 1e-3  # the root, through cm text
    chor.write(tmp_path / "dance.csv", dance)
    csv = chor.read(tmp_path / "dance.csv", keep_height=True)
    assert np.abs(csv.positions - dance.positions).max() < 1e-4
    # the chor CLI reads what Python wrote
    assert re.search(r"^frames +30$", run_chor("info", tmp_path / "dance.bvh"), re.M)


def test_bad_files_are_chors_errors(tmp_path):
    with pytest.raises(chor.InputError, match="nowhere.bvh"):
        chor.read(tmp_path / "nowhere.bvh")
    cut = tmp_path / "cut.bvh"
    cut.write_text(INDIAN.read_text()[:3000])
    with pytest.raises(chor.InputError, match=r"cut\.bvh:\d+: "):
        chor.read(cut)
    with pytest.raises(chor.InputError, match="config.json"):
        chor.load(tmp_path)
    with pytest.raises(chor.ParameterError, match="checkpoint"):
        chor.load(SOURCE / "models/cmu-dance", checkpoint="worst")
    with pytest.raises(chor.ParameterError, match="'.fbx' is not"):
        chor.write(tmp_path / "x.fbx", chor.read(INDIAN)[:10])
    assert issubclass(chor.InputError, ValueError) and issubclass(chor.ParameterError, ValueError)


def test_bad_arrays_are_refused_naming_the_argument(solo, indian):
    good = solo.generate(indian[:300], 10)
    with pytest.raises(TypeError, match=r"prime: dtype float64.*astype\(numpy.float32\)"):
        solo.generate(good.astype(np.float64), 10)
    with pytest.raises(chor.ParameterError, match=r"prime: shape \(10, 75\) is not \(frames, joints, 3\)"):
        solo.generate(good.reshape(10, 75), 10)
    with pytest.raises(chor.ParameterError, match="prime: 24 joints, where the model's skeleton has 25"):
        solo.generate(good[:, :24].copy(), 10)
    spoilt = good.copy()
    spoilt[4, 7, 1] = np.nan
    with pytest.raises(chor.ParameterError, match="prime: frame 4, joint 7, axis y is nan"):
        solo.generate(spoilt, 10)
    with pytest.raises(TypeError, match="prime: a list is not a numpy array"):
        solo.generate(good.tolist(), 10)
    with pytest.raises(chor.ParameterError, match="leader: frame 4"):
        chor.load(SOURCE / "models/salsa-duet").partner_of(spoilt)
    with pytest.raises(chor.ParameterError, match="positions: shape"):
        chor.Clip(good[0], solo.skeleton, 30)
    strided = np.ascontiguousarray(np.stack([good, good], axis=1))[:, 0]  # not contiguous: copied, same frames
    assert not strided.flags.c_contiguous
    assert np.array_equal(solo.generate(strided, 5, seed=3), solo.generate(good, 5, seed=3))


def test_bad_settings_are_refused_naming_them(solo, duet, indian):
    prime = indian[:300]
    with pytest.raises(chor.ParameterError, match="tempreature: not a generation setting .*temperature"):
        solo.generate(prime, 10, tempreature=0.5)
    with pytest.raises(chor.ParameterError, match="temperature: -1"):
        solo.generate(prime, 10, temperature=-1)
    with pytest.raises(chor.ParameterError, match="rigid: 1 is not True or False"):
        solo.generate(prime, 10, rigid=1)
    with pytest.raises(chor.ParameterError, match="variations: 0 is not between 1 and 1024"):
        solo.generate(prime, 10, variations=0)
    with pytest.raises(chor.ParameterError, match="frames: 0"):
        solo.generate(prime, 0)
    with pytest.raises(chor.ParameterError, match="sigma_schedule: 'x' is not SECONDS:FACTOR"):
        solo.generate(prime, 10, sigma_schedule="x")
    with pytest.raises(TypeError, match="reach: a list is not"):
        duet.partner_of(prime, reach=[1])
    with pytest.raises(chor.ParameterError, match="solo model"):
        solo.partner_of(prime)
    with pytest.raises(chor.ParameterError, match="partner model"):
        duet.generate(prime, 10)
    with pytest.raises(chor.InputError, match="1 frame.* needs at least 2"):
        solo.generate(indian[:4], 10)  # one frame at 30 fps
    with pytest.raises(chor.ParameterError, match=r"clip\[0:10:2\]"):
        indian[0:10:2]


def test_import_corpus_is_chor_import(tmp_path):
    inputs = [DATA / "cmu-dance/indian/08.bvh", DATA / "cmu-dance/salsa/01.bvh", DATA / "kinect-v2"]
    run_chor("import", *inputs, "--fps-in", "salsa=60", "--val-fraction", 0.2, "-o", tmp_path / "cli", "--quiet")
    manifest = chor.import_corpus([str(p) for p in inputs], tmp_path / "py", fps_in="salsa=60", val_fraction=0.2)
    assert manifest == json.loads((tmp_path / "cli/corpus.json").read_text())
    assert [c["name"] for c in manifest["clips"]][:2] == ["08", "01"] and manifest["skeleton"]["name"] == "kinect25"
    for clip in manifest["clips"]:
        assert np.array_equal(np.load(tmp_path / "py" / clip["positions"]), np.load(tmp_path / "cli" / clip["positions"]))
    with pytest.raises(chor.ParameterError, match="already exists"):  # it is there: replaced only when asked
        chor.import_corpus([str(inputs[0])], tmp_path / "py")
    assert len(chor.import_corpus([str(inputs[0])], tmp_path / "py", force=True, split="chunks")["clips"]) == 2
    with pytest.raises(chor.ParameterError, match="no inputs"):
        chor.import_corpus([], tmp_path / "none")
    with pytest.raises(chor.ParameterError, match="split: 'halves' is not auto, clips or chunks"):
        chor.import_corpus([str(inputs[0])], tmp_path / "none", split="halves")
    with pytest.raises(chor.ParameterError, match="--split chunks with --couples"):
        chor.import_corpus([str(DATA / "cmu-dance/salsa")], tmp_path / "none", couples=True, split="chunks")
    assert not (tmp_path / "none").exists()


def test_evaluate_is_chor_evals_report(tmp_path):
    corpus = tmp_path / "corpus"
    chor.import_corpus([str(DATA / "cmu-dance/indian")], corpus)
    args = dict(primes=1, prime_seconds=2, seconds=4, variations=1, seed=3)
    report = chor.evaluate(SOURCE / "models/cmu-dance", corpus, **args)
    run_chor("eval", "--model", SOURCE / "models/cmu-dance", "--corpus", corpus, "--primes", 1, "--prime-seconds", 2,
             "--seconds", 4, "--variations", 1, "--seed", 3, "-o", tmp_path / "report.json")
    cli = json.loads((tmp_path / "report.json").read_text())
    for key in ("date",):
        report.pop(key, None), cli.pop(key, None)
    assert set(report["methods"]) == {"model", "constant_velocity", "real"}
    assert report["methods"]["model"]["label"] and report == cli


def test_kinect25_map_is_chor_imports(indian):
    chosen = chor.kinect25_map(indian.skeleton)
    assert chosen["name"] == "cmu" and len(chosen["joints"]) == 25
    assert chosen["joints"]["ElbowRight"]["sources"] == ["rForeArm"] and chosen["joints"]["ElbowRight"]["weights"] in ([], [1.0])
    assert chosen["joints"]["SpineShoulder"]["sources"] == ["rCollar", "lCollar"]
    with pytest.raises(chor.InputError, match="skeleton"):
        chor.kinect25_map(chor.Skeleton(["a", "b", "c"], [-1, 0, 1]))
