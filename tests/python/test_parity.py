"""import chor dances, bit for bit, what chor generate writes with the same seed and settings."""
import threading
import time

import numpy as np
import pytest

import chor
from conftest import DATA, INDIAN, generated, run_chor


def test_a_continuation_is_chor_generates(solo, indian, tmp_path):
    run_chor("generate", "--model", solo.run, "--prime", f"{INDIAN}:0-300", "--frames", 90, "--seed", 7,
             "--format", "npy", "-o", tmp_path, "--quiet")
    [cli] = generated(tmp_path)
    dance = solo.generate(indian[:300], 90, seed=7)
    assert dance.shape == (90, 25, 3) and dance.dtype == np.float32
    assert np.array_equal(dance, cli)


def test_settings_have_the_flags_names(solo, indian, tmp_path):
    run_chor("generate", "--model", solo.run, "--prime", f"{INDIAN}:100-400", "--frames", 60, "--seed", 3,
             "--variations", 2, "--temperature", 0.8, "--no-rigid", "--noise-frames", 0, "--sigma-schedule", "",
             "--include-prime", "--format", "npy", "-o", tmp_path, "--quiet")
    cli = np.stack(generated(tmp_path))
    dance = solo.generate(indian[100:400], 60, variations=2, seed=3, temperature=0.8, rigid=False, noise_frames=0,
                          sigma_schedule="", include_prime=True)
    assert dance.shape == (2, 75 + 60, 25, 3)  # the prime's 300 frames at 120 fps are 75 at 30
    assert np.array_equal(dance, cli)
    assert not np.array_equal(dance, solo.generate(indian[100:400], 60, variations=2, seed=4, temperature=0.8,
                                                   rigid=False, noise_frames=0, sigma_schedule="", include_prime=True))


def test_a_partner_is_chor_generates(duet, tmp_path):
    leader = DATA / "cmu-dance/salsa/01.bvh"
    run_chor("generate", "--model", duet.run, "--partner-of", f"{leader}:0-240", "--fps-in", 60, "--seed", 5,
             "--format", "npy", "-o", tmp_path, "--quiet")
    [cli] = generated(tmp_path)
    follower = duet.partner_of(chor.read(leader, fps_in=60)[:240], seed=5)
    assert follower.shape == cli.shape == (120, 25, 3)
    assert np.array_equal(follower, cli)


def test_a_stream_is_the_continuation_frame_by_frame(solo, indian):
    frames = list(solo.stream(indian[:300], frames=40, seed=2))
    assert len(frames) == 40 and frames[0].shape == (25, 3)
    assert np.array_equal(np.stack(frames), solo.generate(indian[:300], 40, seed=2))
    endless = solo.stream(indian[:300], seed=2)
    for _ in range(100):
        frame = next(endless)
    assert endless.frames_generated == 100 and np.isfinite(frame).all()


def test_an_array_prime_on_the_models_skeleton_dances_as_its_clip(solo, indian):
    prime = solo.generate(indian[:300], 60, seed=1)  # 60 frames on the model's skeleton and rate
    from_array = solo.generate(prime, 30, seed=9)
    from_clip = solo.generate(chor.Clip(prime, solo.skeleton, solo.fps), 30, seed=9)
    assert np.array_equal(from_array, from_clip)


def test_the_arrays_out_are_the_librarys_buffers(solo, indian):
    dance = solo.generate(indian[:300], 30)
    assert not dance.flags.owndata and type(dance.base).__name__ == "PyCapsule"
    view = indian.positions
    assert np.shares_memory(view, np.asarray(indian)) and not view.flags.writeable
    assert view.shape == (len(indian), len(indian.skeleton), 3)


def test_generation_lets_other_threads_run(solo, indian):
    prime = indian[:300]
    done = threading.Event()
    ticks = 0

    def dance():
        solo.generate(prime, 1500, variations=4)
        done.set()

    worker = threading.Thread(target=dance)
    started = time.perf_counter()
    worker.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    seconds = time.perf_counter() - started
    # Holding the GIL, the generation would leave this loop a tick or two; released, it ticks each millisecond or so.
    assert ticks >= 20 and ticks > seconds * 100, (ticks, seconds)


def test_progress_is_told_and_can_stop_it(solo, indian):
    told = []
    solo.generate(indian[:300], 50, progress=lambda done, total: told.append((done, total)))
    assert told[-1] == (50, 50) and len(told) == 50

    def stop(done, total):
        if done == 10:
            raise KeyboardInterrupt

    try:
        solo.generate(indian[:300], 50, progress=stop)
        raise AssertionError("the generation went on")
    except KeyboardInterrupt:
        pass


def test_a_partners_stream_is_partner_of_frame_by_frame(duet, solo, indian):
    leader = solo.generate(indian[:300], 200, seed=3)  # 200 frames on the models' skeleton, at their rate
    whole = duet.partner_of(leader, variations=2, seed=5)
    assert np.array_equal(np.stack(list(duet.stream(leader, variations=2, seed=5)), axis=1), whole)
    # The leader as it comes: half of it, then a frame at a time, each answered before the next arrives.
    live = duet.stream(leader[:100], variations=2, seed=5)
    frames = list(live)
    assert len(frames) == 100
    for t in range(100, 200):
        live.extend_leader(leader[t])
        frames.append(next(live))
    assert np.array_equal(np.stack(frames, axis=1), whole)
    with pytest.raises(chor.ParameterError, match="frame: frame 0, joint 3, axis x is nan"):
        spoilt = leader[0].copy()
        spoilt[3, 0] = np.nan
        live.extend_leader(spoilt)
    with pytest.raises(chor.ParameterError, match="solo model's stream has no leader"):
        solo.stream(indian[:300]).extend_leader(leader[0])
