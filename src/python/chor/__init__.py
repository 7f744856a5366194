"""chor from Python: the library the chor CLI runs, numpy in and numpy out.

    import chor
    model = chor.load("models/cmu-dance")                 # a run folder from chor train
    prime = chor.read("../shared/data/cmu-dance/indian/08.bvh")[:300]   # file frames 0-299
    dance = model.generate(prime, 90, seed=1)             # (90, 25, 3) float32 metres, Y up
    chor.write("out/dance.bvh", chor.Clip(dance, model.skeleton, model.fps))

model.generate(prime, frames=300, variations=1, seed=1, **settings) takes chor
generate's settings by its flags' names (temperature, sigma_scale,
noise_frames, blend_frames, component_temperature, sigma_schedule,
most_likely, rigid, plant_feet, hold_bones, bf16, reach, hold_hands,
include_prime) with its defaults, and with the same seed gives, bit for bit,
the frames chor generate writes. A prime is a chor.Clip (any rig: put on the
model's skeleton as chor generate puts a file) or an array (frames, joints, 3)
float32 on the model's skeleton at its rate. One variation comes back as
(frames, joints, 3), several as (variations, frames, joints, 3).

model.partner_of(leader, ...) dances a partner model's follower for a leader;
model.stream(prime, frames=0) yields frame after frame; chor.import_corpus(
inputs, output, ...) is chor import and chor.evaluate(run, corpus, ...) is
chor eval, each returning its JSON (corpus.json, the report) as a dict. Errors are chor.InputError
(a file, line and field) and chor.ParameterError, both ValueErrors, with the
CLI's messages. Generation releases the GIL.
"""
from ._chor import (Clip, FrameStream, InputError, Model, ParameterError, Skeleton, evaluate, import_corpus, kinect25,
                    kinect25_map, load, read, write)

__all__ = ["Clip", "FrameStream", "InputError", "Model", "ParameterError", "Skeleton", "evaluate", "import_corpus",
           "kinect25", "kinect25_map", "load", "read", "write"]
