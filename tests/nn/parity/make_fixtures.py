#!/usr/bin/python3
"""PyTorch parity fixtures for chor's MDN variants, and the recurrent state of the shared one.

tests/nn/test_parity.cpp holds chor's float path (model_loss) to PyTorch: the
loss, the head outputs, every parameter gradient and the final recurrent state.
The reference model is ../shared/bench/peer_pytorch.py (imported by path, read
only): its peephole LSTM (ChorRNN, cell "peephole", TorchScript), its MDN head
and mdn_nll. That script knows only the paper's configuration (one sigma per
component, target x_{t+1}) and does not save the state, so this one adds:

  peephole-L2-H16-m3-diagonal/        diagonal sigma (a sigma per component and dimension)
  peephole-L2-H16-m3-delta/           delta target, isotropic sigma
  peephole-L2-H16-m3-diagonal-delta/  both
  peephole-L2-H16-m3-state/           h_n, c_n of the shared fixture
                                      (../shared/bench/parity-peephole-L2-H16-m3), recomputed
                                      here from its saved weights and x

The variants, as chor defines them (src/nn/head.hpp, src/nn/model.hpp), in plain torch below:
  - diagonal sigma: head.lin has m * (1 + 2c) outputs, rows
    [alpha logits (m) | log sigma (m x c, component-major) | mu (m x c, component-major)];
    log N_k = -c/2 log(2 pi) - sum_d log sigma_kd - 1/2 sum_d (t_d - mu_kd)^2 / sigma_kd^2.
  - delta target: the means are offsets from the frame read, mu = x_t + z_mu, so the
    NLL is that of t = x_{t+1} - x_t under the mixture of z_mu (the same function).
  NLL = -logsumexp_k (log_softmax(alpha)_k + log N_k), averaged over the T*B frames.
chor floors log sigma at log(sigma_min) = log(1e-4); this script checks that no head
output comes near it, so the floor does not bind and the reference needs none.

Everything else is peer_pytorch.py's dump_state: torch.manual_seed(0) before the model
is built (PyTorch's default initialisation), x = synth_batch(default_rng(3), T+1, B)
time-major [T+1, B, c], the model reads x[:-1], zero initial state, one backward pass.
h_n and c_n are the state after the last step, [L, B, H] (as torch.nn.LSTM's). The LSTM's
weights and x are therefore the shared fixture's in every folder (only the head differs,
with the diagonal sigma), and so are h_n and c_n: the head and the target do not reach
the state.

The float32 parameters and x go through the model in float64 (exactly), and the results
are saved rounded to float32: the reference is then right to float32's rounding, and
the test measures chor's float32 error alone. PyTorch's own float32 pass is not that close: with
the diagonal head an element of its gradients is off by up to 6e-4 (relative, floored
at 1e-3 of the tensor's largest), past the test's 1e-4, where chor's float32 path
(log-sum-exp in double) measured under 3e-5 against the float64 answer; each manifest
records PyTorch's float32 error (pytorch_float32_gradient_error).

Regenerate (Debian's torch; the pyenv python3 on PATH has none), from the repository root:
    /usr/bin/python3 tests/nn/parity/make_fixtures.py
It writes the four folders next to itself (or under --out), overwriting them; the
numbers are deterministic on one machine, and the tests need the files committed
(CI has no torch).
"""
import argparse
import importlib.util
import json
import math
import os
import shutil

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
DEFAULT_PEER = os.path.normpath(os.path.join(REPO, "..", "shared", "bench", "peer_pytorch.py"))
SHARED_FIXTURE = "parity-peephole-L2-H16-m3"

# The existing fixture's configuration (kept small: the files are committed).
LAYERS, HIDDEN, MIX, SEQ, BATCH = 2, 16, 3, 7, 3
SIGMA_MIN = 1e-4  # chor's default ModelConfig::sigma_min


def load_peer(path):
    spec = importlib.util.spec_from_file_location("peer_pytorch", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class DiagonalMDNHead(nn.Module):
    """The MDN head with a sigma per component and dimension (chor's diagonal_sigma)."""

    def __init__(self, hidden, c, m):
        super().__init__()
        self.c, self.m = c, m
        self.lin = nn.Linear(hidden, m * (1 + 2 * c))

    def forward(self, h):
        z = self.lin(h)
        m, c = self.m, self.c
        z_alpha = z[..., :m]
        log_sigma = z[..., m:m + m * c].reshape(*z.shape[:-1], m, c)
        mu = z[..., m + m * c:].reshape(*z.shape[:-1], m, c)
        return z_alpha, log_sigma, mu


def mdn_nll_diagonal(z_alpha, log_sigma, mu, target):
    """mean over frames of -log sum_k alpha_k prod_d N(t_d | mu_kd, sigma_kd^2); log_sigma [..., m, c]."""
    c = target.shape[-1]
    log_alpha = F.log_softmax(z_alpha, dim=-1)                                   # [..., m]
    sq = (target.unsqueeze(-2) - mu) ** 2 * torch.exp(-2.0 * log_sigma)          # [..., m, c]
    log_n = -0.5 * c * math.log(2 * math.pi) - log_sigma.sum(-1) - 0.5 * sq.sum(-1)
    return -torch.logsumexp(log_alpha + log_n, dim=-1).mean()


def nll_by_distributions(z_alpha, log_sigma, mu, target):
    """The same NLL by torch.distributions, in double: an independent check of the two above."""
    za, ls, mu, t = (v.detach().double() for v in (z_alpha, log_sigma, mu, target))
    if ls.dim() == mu.dim() - 1:  # isotropic: one sigma per component
        ls = ls.unsqueeze(-1).expand_as(mu)
    comp = torch.distributions.Independent(torch.distributions.Normal(mu, torch.exp(ls)), 1)
    mix = torch.distributions.MixtureSameFamily(torch.distributions.Categorical(logits=za), comp)
    return -mix.log_prob(t).mean().item()


def save(out_dir, name, tensor):
    np.save(os.path.join(out_dir, name + ".npy"), np.ascontiguousarray(tensor.detach().numpy(), dtype=np.float32))
    return name + ".npy"


def forward_backward(peer, diagonal, delta, dtype):
    """The model as dump_state builds it, one forward/backward in `dtype`: (model, x, outputs, h_n, c_n, target, loss)."""
    c = peer.C_DIM
    torch.manual_seed(0)
    model = peer.ChorRNN("peephole", c, HIDDEN, LAYERS, MIX)
    if diagonal:  # replaces the isotropic head: same parameter names, head.lin.{weight, bias}
        model.head = DiagonalMDNHead(HIDDEN, c, MIX)
    model = model.to(dtype)  # float32 values, exactly, in float64
    x = peer.synth_batch(np.random.default_rng(3), SEQ + 1, BATCH).to(dtype)
    h0, c0 = (s.to(dtype) for s in model.zero_state(BATCH))
    model.zero_grad(set_to_none=True)
    (za, ls, mu), h_n, c_n = model(x[:-1], h0, c0)
    target = x[1:] - x[:-1] if delta else x[1:]
    loss = (mdn_nll_diagonal if diagonal else peer.mdn_nll)(za, ls, mu, target)
    loss.backward()
    return model, x, (za, ls, mu), h_n, c_n, target, loss


def float32_error(model64, model32):
    """How far PyTorch's own float32 gradients are from the float64 ones (the test's measures, worst tensor)."""
    g32 = {n: p.grad.double().numpy() for n, p in model32.named_parameters()}
    normwise = worst = 0.0
    for n, p in model64.named_parameters():
        r = p.grad.numpy()
        normwise = max(normwise, float(np.linalg.norm(g32[n] - r) / np.linalg.norm(r)))
        worst = max(worst, float((np.abs(g32[n] - r) / (np.abs(r) + 1e-3 * np.abs(r).max())).max()))
    return {"normwise": normwise, "worst_element": worst}


def write_fixture(peer, out_dir, diagonal, delta):
    shutil.rmtree(out_dir, ignore_errors=True)
    os.makedirs(out_dir)
    # The reference in float64 from the float32 parameters and x: its values are the exact
    # answer rounded once to float32, so the test measures chor's float32 error alone.
    # (PyTorch's own float32 pass is off by up to 6e-4 in an element of the diagonal
    # head's gradients, as much as chor's tolerances; it is recorded in the manifest.)
    model, x, (za, ls, mu), h_n, c_n, target, loss = forward_backward(peer, diagonal, delta, torch.float64)
    model32, x32, *_ = forward_backward(peer, diagonal, delta, torch.float32)
    assert torch.equal(x32.double(), x)
    for (n, p), (n32, p32) in zip(model.named_parameters(), model32.named_parameters()):
        assert n == n32 and torch.equal(p32.double(), p), n

    check = nll_by_distributions(za, ls, mu, target)
    assert abs(check - loss.item()) < 1e-12 * abs(check), (check, loss.item())
    if diagonal:  # the diagonal NLL with every sigma of a component equal is the isotropic one
        ls_iso = ls[..., 0].detach()
        a = mdn_nll_diagonal(za.detach(), ls_iso.unsqueeze(-1).expand_as(mu), mu.detach(), target).item()
        b = peer.mdn_nll(za.detach(), ls_iso, mu.detach(), target).item()
        assert abs(a - b) < 1e-12 * abs(b), (a, b)
    floor_margin = ls.min().item() - math.log(SIGMA_MIN)
    assert floor_margin > 1.0, f"log sigma {ls.min().item()} near chor's floor log({SIGMA_MIN})"

    files = {"x": save(out_dir, "x", x)}
    params = {}
    for name, prm in model.named_parameters():
        stem = name.replace(".", "_")
        params[name] = {"value": save(out_dir, stem, prm), "grad": save(out_dir, stem + ".grad", prm.grad),
                        "shape": list(prm.shape)}
    for k, v in {"z_alpha": za, "log_sigma": ls, "mu": mu, "h_n": h_n, "c_n": c_n}.items():
        files[k] = save(out_dir, k, v)
    manifest = {
        "cell": "peephole", "layers": LAYERS, "hidden": HIDDEN, "mix": MIX, "c": peer.C_DIM,
        "batch": BATCH, "seq": SEQ,
        "diagonal_sigma": diagonal, "target": "delta" if delta else "absolute", "sigma_min": SIGMA_MIN,
        "loss": loss.item(), "loss_by_torch_distributions": check,
        "min_log_sigma": ls.min().item(),
        "computed_in": "float64 (saved as float32)",
        "pytorch_float32_gradient_error": float32_error(model, model32),
        "files": files, "parameters": params,
        "made_by": "tests/nn/parity/make_fixtures.py with ../shared/bench/peer_pytorch.py's model",
        "torch": torch.__version__,
        "doc": ("One forward/backward of the MDN loss. x [T+1, B, c] time-major float32 "
                "(peer_pytorch.synth_batch, seed 3); the model reads x[:-1] from a zero state; "
                "the target is x[1:] (absolute) or x[1:] - x[:-1] (delta: mu is an offset from the "
                "frame read); loss = mean over the T*B frames of the mixture NLL (natural log, "
                "log-sum-exp). Parameters keep PyTorch's names and layouts: weight_ih [4H, in], "
                "weight_hh [4H, H], bias [4H], gate order i, f, g, o; peepholes w_ci, w_cf (c_{t-1} "
                "into i, f), w_co (c_t into o) [H]; head.lin.weight [out, H] whose rows are "
                "[alpha logits (m) | log sigma (m, or m x c diagonal, component-major) | mu (m x c, "
                "component-major)]. z_alpha [T, B, m]; log_sigma [T, B, m] or [T, B, m, c]; "
                "mu [T, B, m, c]; h_n, c_n [L, B, H]: every layer's state after the last step."),
    }
    with open(os.path.join(out_dir, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    return manifest


def write_shared_state(peer, shared_dir, out_dir):
    """h_n, c_n of the shared fixture: its weights and x through the reference model again."""
    with open(os.path.join(shared_dir, "manifest.json")) as f:
        src = json.load(f)
    model = peer.ChorRNN(src["cell"], src["c"], src["hidden"], src["layers"], src["mix"]).double()
    with torch.no_grad():
        named = dict(model.named_parameters())
        assert set(named) == set(src["parameters"]), sorted(set(named) ^ set(src["parameters"]))
        for name, entry in src["parameters"].items():
            named[name].copy_(torch.from_numpy(np.load(os.path.join(shared_dir, entry["value"]))))
        x = torch.from_numpy(np.load(os.path.join(shared_dir, src["files"]["x"]))).double()
        h0, c0 = (s.double() for s in model.zero_state(src["batch"]))
        (za, ls, mu), h_n, c_n = model(x[:-1], h0, c0)
        loss = peer.mdn_nll(za, ls, mu, x[1:]).item()
    # The same model as the one that made the fixture (in float32): its loss and outputs again.
    assert abs(loss - src["loss"]) < 1e-6 * abs(src["loss"]), (loss, src["loss"])
    assert np.allclose(mu.numpy(), np.load(os.path.join(shared_dir, src["files"]["mu"])), rtol=0, atol=1e-6)
    shutil.rmtree(out_dir, ignore_errors=True)
    os.makedirs(out_dir)
    files = {"h_n": save(out_dir, "h_n", h_n), "c_n": save(out_dir, "c_n", c_n)}
    manifest = {"of": "../shared/bench/" + SHARED_FIXTURE, "layers": src["layers"], "batch": src["batch"],
                "hidden": src["hidden"], "loss_recomputed": loss, "computed_in": "float64 (saved as float32)",
                "files": files,
                "made_by": "tests/nn/parity/make_fixtures.py", "torch": torch.__version__,
                "doc": ("The final recurrent state of the shared fixture, which does not save it: its "
                        "parameters and x run through peer_pytorch.py's ChorRNN (peephole) from a zero "
                        "state, in float64; h_n, c_n [L, B, H], every layer's h and c after the last of the T "
                        "steps. The recomputed loss equals the fixture's (float32) to 1e-6.")}
    with open(os.path.join(out_dir, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    return manifest


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--peer", default=DEFAULT_PEER, help="peer_pytorch.py (default %(default)s)")
    ap.add_argument("--shared-fixture", default=os.path.join(os.path.dirname(DEFAULT_PEER), SHARED_FIXTURE),
                    help="the shared fixture whose state to recompute (default %(default)s)")
    ap.add_argument("--out", default=HERE, help="where the folders go (default %(default)s)")
    args = ap.parse_args()
    peer = load_peer(args.peer)
    peer.set_threads(1)  # one thread: the same sums whatever the machine's cores
    stem = f"peephole-L{LAYERS}-H{HIDDEN}-m{MIX}"
    for suffix, diagonal, delta in [("diagonal", True, False), ("delta", False, True),
                                    ("diagonal-delta", True, True)]:
        m = write_fixture(peer, os.path.join(args.out, f"{stem}-{suffix}"), diagonal, delta)
        print(json.dumps({"fixture": f"{stem}-{suffix}", "loss": m["loss"], "min_log_sigma": m["min_log_sigma"]}))
    m = write_shared_state(peer, args.shared_fixture, os.path.join(args.out, f"{stem}-state"))
    print(json.dumps({"fixture": f"{stem}-state", "loss_recomputed": m["loss_recomputed"]}))


if __name__ == "__main__":
    main()
