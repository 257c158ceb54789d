"""Learner update speed: a reference eager SAC update vs this project's SAC path and TSAC.

    python benchmarks/learner_update.py [--updates 200] [--threads 2] [--device cpu|cuda] [--json]

In one run, on the same synthetic replay data (20-float observations; batch 256; 3 x 256
networks, thesis Table 4.4), it times
  (a) reference: an eager SAC update written the CleanRL way (two separate Q modules, two
      target modules, Adam without fused kernels, a Python loop for the Polyak update,
      actor and alpha updated every step), 7-D actions;
  (b) sac:  this project's SAC path — `TsacLearner` with beta fixed at 1 and one Monte
      Carlo sample, which is exactly SAC's target (the flat-SAC learner of `agents.flat_sac`),
      7-D actions;
  (c) tsac: the full TSAC update, 2-D options, 50 MC samples, in the thesis code's form
      (default: one fresh option in the critic target, V over 50 fresh options for the
      termination's advantage) with the termination learned (initial beta ~0.05) and with
      beta fixed at 0.5 (no V needed: the target alone); and, in the machine's default
      precision, the learned termination updated on every 4th update only
      (`termination_every`, its V with it), and the learned termination with its V from the
      critic target's fresh option and its mirror (`TerminationValue.ANTITHETIC`) or from a
      learned state value (`TerminationValue.NETWORK`) instead of the 50 samples;
  (d) tsac literal: Eqs. 3.5/3.21 literally, V over pi_Omega in every critic target, at the
      initial beta and at beta 0.5 (25 fresh options per row), bfloat16 only;
each of (b) and (c) in float32 and in the bfloat16 precision mode. The cases are timed in
interleaved blocks (so the VM's speed drift hits all alike); prints the median updates/s and
the ratios to (a). This project's learners run as the league calls them (`update_async`, no
host sync per update; on CUDA the update is a CUDA graph after its warm-up) and each block
ends with a sync, so the time is the work's; `--device cuda` puts every case, the reference
included, on the GPU.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from dataclasses import replace

import torch
import torch.nn.functional as F
from torch import nn

from agents.flat_sac import flat_sac_config
from agents.rl.runtime import configure_torch, resolve_device
from agents.tsac import TsacConfig, TsacLearner
from agents.tsac.config import Precision, TerminationValue, TsacForm

BATCH = 256
OBS = 20


class _QNet(nn.Module):
    def __init__(self, act_dim: int) -> None:
        super().__init__()
        self.fc1, self.fc2, self.fc3 = nn.Linear(OBS + act_dim, 256), nn.Linear(256, 256), nn.Linear(256, 256)
        self.out = nn.Linear(256, 1)

    def forward(self, s, a):
        x = torch.cat([s, a], 1)
        return self.out(F.relu(self.fc3(F.relu(self.fc2(F.relu(self.fc1(x)))))))


class _Actor(nn.Module):
    def __init__(self, act_dim: int) -> None:
        super().__init__()
        self.fc1, self.fc2, self.fc3 = nn.Linear(OBS, 256), nn.Linear(256, 256), nn.Linear(256, 256)
        self.mean, self.log_std = nn.Linear(256, act_dim), nn.Linear(256, act_dim)

    def get_action(self, s):
        x = F.relu(self.fc3(F.relu(self.fc2(F.relu(self.fc1(s))))))
        mean, log_std = self.mean(x), torch.tanh(self.log_std(x))
        log_std = -5 + 0.5 * 7 * (log_std + 1)
        normal = torch.distributions.Normal(mean, log_std.exp())
        u = normal.rsample()
        a = torch.tanh(u)
        log_prob = (normal.log_prob(u) - torch.log(1 - a.pow(2) + 1e-6)).sum(1, keepdim=True)
        return a, log_prob


class ReferenceSac:
    """The eager CleanRL-style SAC update, as the peer to measure against."""

    def __init__(self, act_dim: int, device: str = "cpu") -> None:
        self.actor = _Actor(act_dim).to(device)
        self.qf1, self.qf2 = _QNet(act_dim).to(device), _QNet(act_dim).to(device)
        self.qf1_t, self.qf2_t = _QNet(act_dim).to(device), _QNet(act_dim).to(device)
        self.qf1_t.load_state_dict(self.qf1.state_dict())
        self.qf2_t.load_state_dict(self.qf2.state_dict())
        self.q_opt = torch.optim.Adam(list(self.qf1.parameters()) + list(self.qf2.parameters()), lr=3e-4)
        self.a_opt = torch.optim.Adam(self.actor.parameters(), lr=3e-4)
        self.log_alpha = torch.zeros(1, requires_grad=True, device=device)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=1e-5)
        self.target_entropy = -float(act_dim)
        n = 20_000
        self.data = tuple(t.to(device) for t in (torch.randn(n, OBS), torch.rand(n, act_dim) * 2 - 1, torch.randn(n),
                                                  torch.randn(n, OBS), torch.zeros(n)))
        self.device = device

    def update(self) -> None:
        idx = torch.randint(self.data[0].shape[0], (BATCH,), device=self.device)
        s, a, r, s2, d = (t[idx] for t in self.data)
        alpha = self.log_alpha.exp().item()
        with torch.no_grad():
            a2, logp2 = self.actor.get_action(s2)
            min_q = torch.min(self.qf1_t(s2, a2), self.qf2_t(s2, a2)) - alpha * logp2
            y = r.flatten() + (1 - d.flatten()) * 0.995 * min_q.view(-1)
        q1, q2 = self.qf1(s, a).view(-1), self.qf2(s, a).view(-1)
        q_loss = F.mse_loss(q1, y) + F.mse_loss(q2, y)
        self.q_opt.zero_grad()
        q_loss.backward()
        self.q_opt.step()
        pi, logp = self.actor.get_action(s)
        actor_loss = (alpha * logp - torch.min(self.qf1(s, pi), self.qf2(s, pi))).mean()
        self.a_opt.zero_grad()
        actor_loss.backward()
        self.a_opt.step()
        with torch.no_grad():
            _, logp = self.actor.get_action(s)
        alpha_loss = (-self.log_alpha.exp() * (logp + self.target_entropy)).mean()
        self.alpha_opt.zero_grad()
        alpha_loss.backward()
        self.alpha_opt.step()
        for net, target in ((self.qf1, self.qf1_t), (self.qf2, self.qf2_t)):
            for p, tp in zip(net.parameters(), target.parameters()):
                tp.data.copy_(0.003 * p.data + (1 - 0.003) * tp.data)


def project_learner(config: TsacConfig, device: str = "cpu") -> TsacLearner:
    config = replace(config, buffer_size=20_000, critic_warmup=0, actor_warmup=0, termination_warmup=0)
    learner = TsacLearner(config, seed=0, device=device)
    g = torch.Generator().manual_seed(0)
    n = config.buffer_size
    low, high = torch.tensor(config.option_low), torch.tensor(config.option_high)
    option = low + (high - low) * torch.rand(n, config.option_dim, generator=g)
    from agents.rl.replay import Batch

    learner.add_batch(Batch.one_step(torch.randn(n, OBS, generator=g), option, option, torch.randn(n, generator=g),
                                     torch.randn(n, OBS, generator=g), torch.zeros(n)))
    return learner


def interleaved_rates(cases: dict, updates: int, rounds: int = 10, sync=lambda: None,
                      warmup: int = 8) -> dict[str, float]:
    """Updates/s of each case, timed in `rounds` interleaved blocks of updates/rounds each
    (round robin over the cases, so a drift of the machine's speed hits all of them alike);
    the median block rate per case, after `warmup` untimed updates of each. Each block ends
    with `sync()` (the GPU's queue drained)."""
    for update in cases.values():
        for _ in range(warmup):  # on CUDA: a graphed learner's side-stream warm-ups and its capture
            update()
    per_block = max(updates // rounds, 1)
    samples: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(rounds):
        for name, update in cases.items():
            start = time.perf_counter()
            for _ in range(per_block):
                update()
            sync()
            samples[name].append(per_block / (time.perf_counter() - start))
    return {name: float(statistics.median(v)) for name, v in samples.items()}


def add_timing_arguments(parser: argparse.ArgumentParser) -> None:
    """--rounds and --warmup of `interleaved_rates` (small ones for a quick check that the script runs)."""
    parser.add_argument("--rounds", type=int, default=10, help="interleaved timing blocks per case (default 10)")
    parser.add_argument("--warmup", type=int, default=8, help="untimed updates of each case first (default 8)")


def benchmark_device(parser: argparse.ArgumentParser, args: argparse.Namespace) -> str:
    """`--device` resolved (one parser error where it is absent), torch on `--threads`
    threads, seeded: the set-up the learner benchmarks share."""
    if args.rounds < 1 or args.warmup < 1:
        parser.error(f"--rounds and --warmup must be >= 1, got {args.rounds} and {args.warmup}")
    try:
        device = str(resolve_device(args.device))
    except ValueError as exc:
        parser.error(str(exc))
    configure_torch(args.threads)
    torch.manual_seed(0)
    return device


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--updates", type=int, default=200)
    add_timing_arguments(parser)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--device", choices=("cpu", "cuda"), default="cpu", help="where every case runs (default cpu)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    device = benchmark_device(parser, args)

    def ours(config: TsacConfig):
        return project_learner(config, device).update_async

    updates = {"reference eager SAC": ReferenceSac(7, device).update}
    for precision in (Precision.FLOAT32, Precision.BFLOAT16):
        tag = precision.value
        tsac = TsacConfig(precision=precision, termination_value=TerminationValue.MONTE_CARLO)
        updates[f"sac path ({tag})"] = ours(flat_sac_config(precision=precision))
        updates[f"tsac, 50 MC, learned beta ({tag})"] = ours(tsac)
        updates[f"tsac, beta 0.5 ({tag})"] = ours(replace(tsac, fixed_beta=0.5))
    delayed = TsacConfig(termination_every=4, termination_value=TerminationValue.MONTE_CARLO)  # default precision
    updates[f"tsac, 50 MC, learned beta every 4th ({delayed.precision.value})"] = ours(delayed)
    for value in (TerminationValue.ANTITHETIC, TerminationValue.NETWORK):
        config = TsacConfig(termination_value=value)
        name = "antithetic pair" if value is TerminationValue.ANTITHETIC else "state value"
        updates[f"tsac, {name}, learned beta ({config.precision.value})"] = ours(config)
    literal = TsacConfig(form=TsacForm.LITERAL, termination_value=TerminationValue.MONTE_CARLO)
    updates["tsac literal, 50 MC, initial beta (bfloat16)"] = ours(literal)
    updates["tsac literal, 50 MC, beta 0.5 (bfloat16)"] = ours(replace(literal, fixed_beta=0.5))
    sync = torch.cuda.synchronize if device.startswith("cuda") else (lambda: None)
    cases = interleaved_rates(updates, args.updates, rounds=args.rounds, sync=sync, warmup=args.warmup)
    reference = cases["reference eager SAC"]
    if args.json:
        print(json.dumps({"updates_per_s": cases, "ratio_to_reference": {k: v / reference for k, v in cases.items()}}))
        return
    print(f"batch {BATCH}, 3 x 256 networks, {args.threads} threads, device {device}, {args.updates} timed updates "
          f"each (10 interleaved blocks, median)")
    for name, value in cases.items():
        print(f"{name:46s} {value:7.1f} updates/s   {value / reference:5.2f} x reference")


if __name__ == "__main__":
    main()
