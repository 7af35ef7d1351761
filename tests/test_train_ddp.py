"""Two gloo processes on the CPU train DAVE-NN through DDP and end with identical weights."""

from __future__ import annotations

import os
import socket
import sys
from pathlib import Path

import torch
import torch.multiprocessing as mp

HERE = Path(__file__).parent


def _worker(rank: int, world: int, port: int, log: str, out: str) -> None:
    sys.path.insert(0, str(HERE))
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), WORLD_SIZE=str(world),
                      RANK=str(rank), LOCAL_RANK=str(rank))
    torch.set_num_threads(1)
    from learned_fixtures import tiny_dave

    from fusionodom.train import fit

    # Different seeds per rank would start from different weights: DDP must broadcast
    # rank 0's and then keep them equal by averaging the gradients.
    cfg = tiny_dave(epochs=1, seed=0)
    torch.manual_seed(100 + rank)
    r = fit(cfg, [log], [log], Path(out) / "ddp.pt", progress=False, max_steps=2)
    torch.save({k: v.detach().clone() for k, v in r.model.state_dict().items()},
               Path(out) / f"rank{rank}.pt")
    torch.distributed.destroy_process_group()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_two_gloo_ranks_hold_identical_weights(tmp_path):
    from learned_fixtures import tiny_log

    from fusionodom.estimators.learned import DaveNet

    log = tiny_log(tmp_path / "log", seed=31)
    mp.spawn(_worker, args=(2, _free_port(), str(log), str(tmp_path)), nprocs=2, join=True)
    w0 = torch.load(tmp_path / "rank0.pt", weights_only=True)
    w1 = torch.load(tmp_path / "rank1.pt", weights_only=True)
    assert w0.keys() == w1.keys()
    for k in w0:
        torch.testing.assert_close(w0[k], w1[k], rtol=0, atol=0, msg=k)
    # And the weights moved: they are not the initial ones of either seed.
    from learned_fixtures import tiny_dave

    torch.manual_seed(0)
    init = DaveNet(tiny_dave().net).state_dict()
    moved = [k for k in w0 if w0[k].is_floating_point() and not torch.equal(w0[k], init[k])]
    assert len(moved) > len(w0) // 2
    ck = torch.load(tmp_path / "ddp.pt", weights_only=True)
    assert ck["history"][0]["val_samples"] == len(__import__("fusionodom").RadarLog(log)) - 1
    # Rank 0 calibrated the best checkpoint on every validation scan (not its shard).
    assert ck["calibration"]["report"]["samples"] == ck["history"][0]["val_samples"]
