"""How close the learner's update comes to the machine's matrix rate on its own shapes.

    python benchmarks/learner_roofline.py [--updates 100] [--threads 2] [--device cpu|cuda] [--json]

For each case (the reference eager SAC, this project's SAC path, TSAC with β fixed at 0.5,
the default learned termination with the antithetic V, the state-value V and the thesis's
50-sample V), in one run:
  * FLOP/update: one update counted by torch's own `FlopCounterMode` (forward, backward and
    the target passes: every matmul the update runs);
  * the matrix rate attained on the update's shapes: every matmul of one update (mm, addmm,
    bmm, baddbmm), recorded with its operands' exact shapes, strides and dtypes, replayed
    alone on fresh tensors of that layout; its FLOPs over its time. That is the roofline
    the update could reach if nothing but its matrix products cost time;
  * the update's own rate (updates/s, `update_async` as the league calls it) and its
    GFLOP/s, and the ratio of the two rates: the share of the update's time that is matrix
    work. The rest is element-wise kernels, allocation, the optimiser and Python.
The updates and the replays are timed in one round robin of interleaved blocks
(`learner_update.interleaved_rates`), so a drift of the VM's speed hits every case alike. Also printed: the
plain matrix rate at 256 x 256 x 256 and 12,800 x 256 x 256, for scale.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import torch
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils.flop_counter import FlopCounterMode

sys.path.insert(0, str(Path(__file__).resolve().parent))
from learner_update import (ReferenceSac, add_timing_arguments, benchmark_device, interleaved_rates,  # noqa: E402
                            project_learner)

from agents.flat_sac import flat_sac_config  # noqa: E402
from agents.tsac import TsacConfig  # noqa: E402
from agents.tsac.config import TerminationValue  # noqa: E402

aten = torch.ops.aten
MATMULS = {aten.mm.default, aten.addmm.default, aten.bmm.default, aten.baddbmm.default}


@dataclass(frozen=True)
class Operand:
    shape: tuple[int, ...]
    stride: tuple[int, ...]
    dtype: torch.dtype


@dataclass(frozen=True)
class MatmulCall:
    op: torch._ops.OpOverload
    operands: tuple[Operand | object, ...]
    """Each positional argument: a tensor's layout, or the value itself (alpha, beta)."""
    kwargs: tuple[tuple[str, object], ...]


class MatmulRecorder(TorchDispatchMode):
    """Records every matmul-family call below autograd (forward and backward alike)."""

    def __init__(self) -> None:
        super().__init__()
        self.calls: list[MatmulCall] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        if func in MATMULS:
            operands = tuple(Operand(tuple(a.shape), tuple(a.stride()), a.dtype) if isinstance(a, torch.Tensor) else a
                             for a in args)
            self.calls.append(MatmulCall(func, operands, tuple(sorted(kwargs.items()))))
        return func(*args, **kwargs)


def counted_flops(update, device: str) -> tuple[int, list[MatmulCall]]:
    """One `update()` under torch's FLOP counter and the matmul recorder: (FLOPs, calls)."""
    recorder = MatmulRecorder()
    with FlopCounterMode(display=False) as counter, recorder:
        update()
        if device.startswith("cuda"):
            torch.cuda.synchronize()
    return counter.get_total_flops(), recorder.calls


def matmul_replay(calls: list[MatmulCall], device: str):
    """A callable running `calls` on fresh operands of the recorded layouts, and its FLOPs
    as the counter counts them (the same figure as the update's, checked by the caller)."""
    def materialise(operand):
        if not isinstance(operand, Operand):
            return operand
        # The storage the layout spans (an expanded operand's stride-0 rows share theirs).
        span = 1 + sum((size - 1) * stride for size, stride in zip(operand.shape, operand.stride))
        storage = torch.empty(span, dtype=operand.dtype, device=device).uniform_(-1, 1)
        return storage.as_strided(operand.shape, operand.stride)

    prepared = [(call.op, [materialise(o) for o in call.operands], dict(call.kwargs)) for call in calls]

    def run() -> None:
        for op, args, kwargs in prepared:
            op(*args, **kwargs)

    with FlopCounterMode(display=False) as counter:
        run()
    return run, counter.get_total_flops()


def plain_matmul_rates(device: str, seconds: float = 0.5) -> dict[str, float]:
    """GFLOP/s of a plain contiguous float32 matmul at the learner's two typical shapes."""
    rates = {}
    for rows in (256, 12_800):
        a = torch.randn(rows, 256, device=device)
        b = torch.randn(256, 256, device=device)
        for _ in range(3):
            a @ b
        n, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            a @ b
            n += 1
        if device.startswith("cuda"):
            torch.cuda.synchronize()
        rates[f"{rows} x 256 x 256"] = 2 * rows * 256 * 256 * n / (time.perf_counter() - start) / 1e9
    return rates


def cases(device: str) -> dict[str, object]:
    """name -> an update callable (each its own learner on its own synthetic replay)."""
    def ours(config: TsacConfig):
        return project_learner(config, device).update_async

    base = TsacConfig()
    return {
        "reference eager SAC": ReferenceSac(7, device).update,
        "sac path": ours(flat_sac_config()),
        "tsac, beta 0.5": ours(replace(base, fixed_beta=0.5)),
        "tsac, learned beta, antithetic V (default)": ours(base),
        "tsac, learned beta, state-value V": ours(replace(base, termination_value=TerminationValue.NETWORK)),
        "tsac, learned beta, 50 MC V (thesis)": ours(replace(base, termination_value=TerminationValue.MONTE_CARLO)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--updates", type=int, default=100, help="timed updates per case (default 100)")
    add_timing_arguments(parser)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--device", choices=("cpu", "cuda"), default="cpu")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.updates < 1:
        parser.error(f"--updates must be >= 1, got {args.updates}")
    device = benchmark_device(parser, args)
    sync = torch.cuda.synchronize if device.startswith("cuda") else (lambda: None)

    updates = cases(device)
    for update in updates.values():  # past the lazy set-up (and, on CUDA, the graph capture)
        for _ in range(args.warmup):
            update()
    sync()
    flops, replays = {}, {}
    for name, update in updates.items():
        flops[name], calls = counted_flops(update, device)
        replays[name], replay_flops = matmul_replay(calls, device)
        if replay_flops != flops[name]:
            raise RuntimeError(f"{name}: the replay counts {replay_flops} FLOPs, the update {flops[name]}")
    # One round robin over updates and replays alike: the VM's speed drifts within minutes.
    rates = interleaved_rates(updates | {f"{name} [matmuls]": run for name, run in replays.items()}, args.updates,
                              rounds=args.rounds, sync=sync, warmup=args.warmup)
    update_rate = {name: rates[name] for name in updates}
    replay_rate = {name: rates[f"{name} [matmuls]"] for name in updates}
    rows = {}
    for name in updates:
        gflop = flops[name] / 1e9
        rows[name] = {"gflop_per_update": gflop, "updates_per_s": update_rate[name],
                      "update_gflop_s": gflop * update_rate[name], "matmul_gflop_s": gflop * replay_rate[name],
                      "ratio": update_rate[name] / replay_rate[name]}
    plain = plain_matmul_rates(device)
    reference = update_rate["reference eager SAC"]
    if args.json:
        print(json.dumps({"device": device, "threads": args.threads, "cases": rows, "plain_matmul_gflop_s": plain,
                          "sac_path_to_reference": update_rate["sac path"] / reference}))
        return
    print(f"batch 256, 3 x 256 networks, {args.threads} threads, device {device}, {args.updates} timed updates each "
          "(10 interleaved blocks, median)")
    print(f"{'case':44s} {'GFLOP/upd':>9s} {'upd/s':>7s} {'GFLOP/s':>8s} {'matmul GFLOP/s':>14s} {'ratio':>6s}")
    for name, r in rows.items():
        print(f"{name:44s} {r['gflop_per_update']:9.3f} {r['updates_per_s']:7.1f} {r['update_gflop_s']:8.1f} "
              f"{r['matmul_gflop_s']:14.1f} {r['ratio']:6.2f}")
    print("plain float32 matmul: " + ", ".join(f"{k} {v:.0f} GFLOP/s" for k, v in plain.items()))
    print(f"sac path / reference = {update_rate['sac path'] / reference:.2f}; "
          f"default learned termination / beta 0.5 = "
          f"{update_rate['tsac, learned beta, antithetic V (default)'] / update_rate['tsac, beta 0.5']:.2f}")


if __name__ == "__main__":
    main()
