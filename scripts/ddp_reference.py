#!/usr/bin/python3
"""The PyTorch reference's training step, data-parallel: N processes, each with
its share of the batch and 1 thread (or --threads), gradients averaged by
torch DistributedDataParallel over gloo, as chor train under mpirun -np N.

It reuses the model, data and step of ../shared/bench/peer_pytorch.py
(ChorRNN, synth_batch, mdn_nll; RMSprop lr 1e-3, clip 1.0) and prints one JSON
line from rank 0: frames_per_s = global batch x seq per second of full steps.
Run it as scripts/bench-parallel.sh does (OpenBLAS's OpenMP build, tcmalloc).
"""
import argparse
import json
import os
import statistics
import sys
import time

import numpy as np
import torch
import torch.distributed as dist
import torch.multiprocessing as mp

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "shared", "bench"))
import peer_pytorch as peer  # noqa: E402


def rank_main(rank, args, port):
    os.environ["MASTER_ADDR"] = "127.0.0.1"
    os.environ["MASTER_PORT"] = str(port)
    dist.init_process_group("gloo", rank=rank, world_size=args.ranks)
    peer.set_threads(args.threads)
    torch.manual_seed(0)
    model = peer.ChorRNN(args.cell, peer.C_DIM, args.hidden, args.layers, args.mix)
    ddp = torch.nn.parallel.DistributedDataParallel(model, bucket_cap_mb=args.bucket_mb)
    local = args.batch // args.ranks + (1 if rank < args.batch % args.ranks else 0)
    rng = np.random.default_rng(1 + rank)
    pool = [peer.synth_batch(rng, args.seq + 1, local) for _ in range(4)]
    params = list(ddp.parameters())
    opt = torch.optim.RMSprop(params, lr=1e-3)
    h0, c0 = model.zero_state(local)
    times = []
    for s in range(args.warmup + args.steps):
        data = pool[s % len(pool)]
        dist.barrier()
        t0 = time.perf_counter()
        opt.zero_grad(set_to_none=True)
        (za, ls, mu), _, _ = ddp(data[:-1], h0, c0)
        peer.mdn_nll(za, ls, mu, data[1:]).backward()  # DDP averages the gradients here
        torch.nn.utils.clip_grad_norm_(params, 1.0)
        opt.step()
        if s >= args.warmup:
            times.append(time.perf_counter() - t0)
    if rank == 0:
        med = statistics.median(times)
        n = sum(p.numel() for p in model.parameters())
        print(json.dumps({"impl": "pytorch-ddp", "cell": args.cell, "ranks": args.ranks, "threads": args.threads,
                          "layers": args.layers, "hidden": args.hidden, "mix": args.mix, "batch": args.batch,
                          "seq": args.seq, "frames_per_s": args.batch * args.seq / med, "median_step_s": med,
                          "bytes_per_step": 4 * n, "torch": torch.__version__}), flush=True)
    dist.destroy_process_group()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--cell", choices=["fused", "peephole"], default="fused")
    ap.add_argument("--layers", type=int, default=3)
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--mix", type=int, default=8)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--seq", type=int, default=128)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--bucket-mb", type=float, default=25)
    ap.add_argument("--port", type=int, default=29517)
    args = ap.parse_args()
    mp.spawn(rank_main, args=(args, args.port), nprocs=args.ranks, join=True)


if __name__ == "__main__":
    main()
