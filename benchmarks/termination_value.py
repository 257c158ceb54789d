"""How well each estimate of the termination's V(s') does, on a trained run's own states.

    python benchmarks/termination_value.py RUN_DIR [--states 2048] [--reference 1000] [--fit 64,64 256,256,256]
                                           [--fit-updates 3000] [--seed 0] [--json]

V(s') = E_{w' ~ pi_psi(.|s')} min_j Q'_j(s', w') is what the termination's advantage
A = Q'(s', w~) - V(s') + v compares a kept option against (the thesis code's form). On
`--states` transitions drawn from the run's replay buffer, with its latest checkpoint's actor
and target critics, each estimate is set against a `--reference`-sample Monte Carlo mean:

  mc-50      the thesis's estimate: the mean over 50 fresh options (12,800 critic rows a batch)
  network    the run's learned state value V_xi(s') (`TerminationValue.NETWORK`), if it has one
  mean       the critic at the policy's mean option, min Q'(s', tanh(mu)) (one row a state)
  mc-K       the mean over K = 1, 2, 4 fresh options
  mc-K antithetic  the same in pairs drawn from noise e and -e (K = 2, 4)
  antithetic pair  the critic target's own fresh option w' = f(e) (which the advantage judges
             where the option ends) and its mirror f(-e): one extra critic row a state
             (`TerminationValue.ANTITHETIC`)
  fit-W,W    a state value of those hidden widths fitted afresh here (`--fit`), on the run's
             frozen actor and target critics, with the learner's loss for `--fit-updates`
             minibatches of 256: what another width would give, on the same run

For each: bias and spread of (estimate - reference) and its RMSE, beside the reference's own
spread across states (the scale an estimator has to resolve); and the sign agreement of the
advantage it gives (unclipped, at the same w~ the learner would judge) with the reference's
and with the thesis's 50-sample one.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from agents.rl.networks import StateValueNet, twin_forward
from agents.tsac import losses
from checkpoints.files import CheckpointError, latest_checkpoint
from agents.tsac.learner import TsacLearner


def mc_values(learner: TsacLearner, s2: torch.Tensor, samples: int, generator: torch.Generator,
              chunk_rows: int = 262_144, antithetic: bool = False) -> torch.Tensor:
    """The mean of min Q' over `samples` fresh options per state (B,), in chunks of states;
    `antithetic`: the options in pairs drawn from noise e and -e (an even `samples`)."""
    mean, log_std = learner.actor.distribution(s2)
    per_chunk = max(chunk_rows // samples, 1)
    out = []
    for start in range(0, s2.shape[0], per_chunk):
        rows = slice(start, start + per_chunk)
        n = s2[rows].shape[0]
        if antithetic:
            half = torch.randn((n, samples // 2, learner.config.option_dim), generator=generator)
            noise = torch.cat([half, -half], dim=1).reshape(n * samples, -1)
        else:
            noise = torch.randn((n * samples, learner.config.option_dim), generator=generator)
        w, _ = learner.actor.squash(mean[rows].repeat_interleave(samples, 0), log_std[rows].repeat_interleave(samples, 0), noise)
        x = torch.cat([s2[rows].repeat_interleave(samples, 0), w], dim=1)
        q = twin_forward(x, learner.critic_target.params(), 2).min(dim=0).values
        out.append(q.view(n, samples).mean(dim=1))
    return torch.cat(out)


def min_q(learner: TsacLearner, s2: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    return twin_forward(torch.cat([s2, w], dim=1), learner.critic_target.params(), 2).min(dim=0).values


def fit_state_value(learner: TsacLearner, hidden: tuple[int, ...], updates: int, seed: int) -> StateValueNet:
    """A state value fitted as the learner fits its own (`losses.value_loss` onto one fresh
    option's min Q' per row), on the run's replay with its actor and critics frozen."""
    torch.manual_seed(seed)
    value = StateValueNet(learner.config.obs_dim, hidden)
    optimiser = torch.optim.Adam(value.parameters(), lr=learner.config.value_lr)
    generator = torch.Generator().manual_seed(seed)
    for _ in range(updates):
        s2 = learner.buffer.sample(learner.config.batch_size, generator).next_obs
        with torch.no_grad():
            target = min_q(learner, s2, learner.actor.sample(s2, generator)[0])
        loss = losses.value_loss(value(s2), target)
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
    return value


@torch.no_grad()
def compare(learner: TsacLearner, states: int, reference_samples: int, seed: int,
            fitted: dict[str, StateValueNet] | None = None) -> dict:
    generator = torch.Generator().manual_seed(seed)
    batch = learner.buffer.sample(states, generator)
    s2, w = batch.next_obs, batch.option_boot
    reference = mc_values(learner, s2, reference_samples, generator)
    estimates = {"mc-50": mc_values(learner, s2, 50, generator), "mean": min_q(learner, s2, learner.actor.mode(s2))}
    for k in (1, 2, 4):
        estimates[f"mc-{k}"] = mc_values(learner, s2, k, generator)
    for k in (2, 4):
        estimates[f"mc-{k} antithetic"] = mc_values(learner, s2, k, generator, antithetic=True)
    if learner.value is not None:
        estimates["network"] = learner.value(s2)
    for name, value in (fitted or {}).items():
        estimates[name] = value(s2)
    # The option the advantage judges, as the learner draws it: keep w with 1 - beta(s', w),
    # else the critic target's fresh option w' = f(e).
    beta = learner.beta(s2, w)
    mean, log_std = learner.actor.distribution(s2)
    noise = torch.randn(mean.shape, generator=generator)
    fresh, _ = learner.actor.squash(mean, log_std, noise)
    # The antithetic estimate: the fresh option's value and its mirror f(-e)'s, averaged.
    estimates["antithetic pair"] = 0.5 * (min_q(learner, s2, fresh) + min_q(learner, s2, learner.actor.squash(mean, log_std, -noise)[0]))
    keep = torch.rand(states, generator=generator) >= beta
    q_judged = min_q(learner, s2, torch.where(keep.unsqueeze(1), w, fresh))
    bonus = learner.config.adv_bonus

    def positive(v: torch.Tensor) -> torch.Tensor:
        return q_judged - v + bonus > 0

    result = {"states": states, "reference_samples": reference_samples,
              "reference_mean": float(reference.mean()), "reference_spread_across_states": float(reference.std()),
              "beta_mean": float(beta.mean()), "beta_quantiles_10_50_90": [float(q) for q in beta.quantile(torch.tensor([0.1, 0.5, 0.9]))],
              "beta_share_below_0.1": float((beta < 0.1).float().mean()), "beta_share_above_0.9": float((beta > 0.9).float().mean()),
              "estimates": {}}
    for name, v in estimates.items():
        error = v - reference
        result["estimates"][name] = {
            "bias": float(error.mean()), "spread": float(error.std()), "rmse": float(error.pow(2).mean().sqrt()),
            "sign_agreement_with_reference": float((positive(v) == positive(reference)).float().mean()),
            "sign_agreement_with_mc_50": float((positive(v) == positive(estimates["mc-50"])).float().mean()),
        }
    return result


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="a training or league run with checkpoints/latest")
    parser.add_argument("--states", type=int, default=2048, help="replayed transitions compared")
    parser.add_argument("--reference", type=int, default=1000, help="fresh options of the reference V")
    parser.add_argument("--fit", nargs="*", default=[], metavar="W,W",
                        help="hidden widths of state values to fit afresh on the run (e.g. 64,64 256,256,256)")
    parser.add_argument("--fit-updates", type=int, default=3000, help="minibatches each fitted state value sees")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    try:
        widths = [tuple(int(w) for w in spec.split(",")) for spec in args.fit]
    except ValueError:
        parser.error(f"--fit takes widths like 64,64, got {args.fit}")
    if any(not w or min(w) <= 0 for w in widths) or args.fit_updates < 1:
        parser.error("--fit widths must be positive and --fit-updates >= 1")
    if args.states < 2 or args.reference < 50:
        parser.error("--states must be >= 2 and --reference >= 50")
    checkpoint = latest_checkpoint(args.run_dir / "checkpoints")
    if checkpoint is None:
        parser.error(f"{args.run_dir} has no checkpoints/latest")
    try:
        learner = TsacLearner.load(checkpoint)
    except CheckpointError as error:
        parser.error(str(error))
    if len(learner.buffer) < args.states:
        parser.error(f"{checkpoint} holds {len(learner.buffer)} transitions, fewer than --states {args.states}")
    torch.set_num_threads(2)
    fitted = {f"fit-{','.join(map(str, w))}": fit_state_value(learner, w, args.fit_updates, args.seed) for w in widths}
    result = compare(learner, args.states, args.reference, args.seed, fitted) | {"checkpoint": str(checkpoint)}
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"{checkpoint}: {args.states} replayed states, reference V over {args.reference} fresh options "
          f"(mean {result['reference_mean']:.2f}, spread across states {result['reference_spread_across_states']:.2f}), "
          f"beta mean {result['beta_mean']:.3f}")
    q10, q50, q90 = result["beta_quantiles_10_50_90"]
    print(f"beta(s', w) on those states: 10/50/90 % quantiles {q10:.3f} / {q50:.3f} / {q90:.3f}, "
          f"{result['beta_share_below_0.1']:.0%} below 0.1, {result['beta_share_above_0.9']:.0%} above 0.9")
    print(f"{'estimate':18s} {'bias':>8s} {'spread':>8s} {'rmse':>8s}   sign of A agrees with: reference  mc-50")
    for name, e in result["estimates"].items():
        print(f"{name:18s} {e['bias']:8.3f} {e['spread']:8.3f} {e['rmse']:8.3f}   "
              f"{e['sign_agreement_with_reference']:26.3f} {e['sign_agreement_with_mc_50']:6.3f}")


if __name__ == "__main__":
    main()
