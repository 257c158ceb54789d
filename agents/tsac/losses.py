"""The TSAC targets and losses (thesis §3.3, Eqs. 3.4-3.21) as pure functions of tensors.

Two forms (`TsacForm`): the thesis code's (one fresh option in the critic target, a clipped
advantage against V over fresh options) and the literal equations. Shapes: B transitions,
M Monte Carlo samples per transition. The literal form's Monte Carlo V(s') draws M
options from pi_Omega(.|s', w) (Eq. 3.8): each keeps w with probability 1 - beta(s', w),
else is a fresh option from pi_psi(.|s'). A kept option is worth Q(s', w), which the target
needs anyway, so only the fresh ones cost a critic evaluation (`mc_value` takes their
values flat, in row-major order of `~keep`).
"""

from __future__ import annotations

import torch


def mc_value(
    q_kept: torch.Tensor, keep: torch.Tensor, q_fresh: torch.Tensor, log_prob_fresh: torch.Tensor, alpha: float | torch.Tensor
) -> torch.Tensor:
    """V(s') = 1/M sum_m [keep_m ? Q(s', w) : Q(s', w'_m) - alpha log pi(w'_m|s')]  (B,).

    q_kept (B,); keep (B, M) bool; q_fresh and log_prob_fresh (K,) with K = (~keep).sum().
    alpha = 0 gives the plain expectation of Eq. 3.21.
    """
    values = q_kept.unsqueeze(1).expand_as(keep).clone()
    values[~keep] = q_fresh - alpha * log_prob_fresh
    return values.mean(dim=1)


def value_on_arrival(beta_next: torch.Tensor, q_kept: torch.Tensor, v_next: torch.Tensor) -> torch.Tensor:
    """U(w, s') = (1 - beta(s', w)) Q(s', w) + beta(s', w) V(s')  (Eq. 3.5)."""
    return (1.0 - beta_next) * q_kept + beta_next * v_next


def critic_target(
    reward: torch.Tensor,
    done: torch.Tensor,
    gamma: float | torch.Tensor,
    u_next: torch.Tensor,
    entropy_current: torch.Tensor | None = None,
    terminal_value: torch.Tensor | None = None,
) -> torch.Tensor:
    """y = r + gamma (1 - done) U(w, s') [+ gamma done V_end with `terminal_value` = V_end]
    [- alpha log pi(w|s) with `entropy_current` = alpha log pi(w_t|s_t), thesis Eq. 3.4
    literally]. For n-step rows r is the discounted return and gamma the per-row
    gamma ** steps."""
    y = reward + gamma * (1.0 - done) * u_next
    if terminal_value is not None:
        y = y + gamma * done * terminal_value
    return y if entropy_current is None else y - entropy_current


def play_on_value(u_next: torch.Tensor, done: torch.Tensor) -> torch.Tensor:
    """The mean of U(w, s') over the non-terminal rows (0 if there are none): what playing on
    is worth, for `TerminalValue.PLAY_ON`. No data-dependent shape (CUDA-graph safe)."""
    live = 1.0 - done
    return (u_next * live).sum() / live.sum().clamp_min(1.0)


def critic_loss(q_pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """J_Q = E[1/2 (Q_j(s, w) - y)^2] summed over the critics j: q_pred (J, B), target (B,)."""
    return 0.5 * (q_pred - target.unsqueeze(0)).pow(2).mean(dim=1).sum()


def value_loss(v_pred: torch.Tensor, v_target: torch.Tensor) -> torch.Tensor:
    """J_V = E[1/2 (V_xi(s') - min_j Q'_j(s', w'))^2], w' ~ pi_psi(.|s') one fresh option per
    row: its minimiser is E_pi min Q'(s', .), the V of the termination's advantage."""
    return 0.5 * (v_pred - v_target.detach()).pow(2).mean()


def actor_loss(alpha: float | torch.Tensor, log_prob: torch.Tensor, q_min: torch.Tensor) -> torch.Tensor:
    """J_pi = E[alpha log pi(w~|s) - min_j Q_j(s, w~)]  (Eqs. 3.10, 3.13)."""
    return (alpha * log_prob - q_min).mean()


def alpha_loss(log_alpha: torch.Tensor, log_prob: torch.Tensor, target_entropy: float) -> torch.Tensor:
    """J(alpha) = E[-alpha (log pi + H~)] with alpha = exp(log_alpha)  (Eq. 3.16)."""
    return -(log_alpha.exp() * (log_prob.detach() + target_entropy)).mean()


def prior_kl(mean: torch.Tensor, log_std: torch.Tensor, prior_std: float | torch.Tensor) -> torch.Tensor:
    """KL(pi(.|s) || p) of the actor's Gaussian N(mean, exp(log_std)^2) before squashing to
    the prior p = N(0, prior_std^2) per dimension (prior_std a number, or one per dimension),
    summed over dimensions (B,):
    sum_d [log(prior_std / sigma_d) + (sigma_d^2 + mean_d^2) / (2 prior_std^2) - 1/2].
    Both distributions go through the same squash (tanh, then the box's affine map), and a
    KL is unchanged by a bijection applied to both: this is also the KL of the options."""
    var_ratio = torch.exp(2.0 * log_std) / prior_std**2
    return 0.5 * (var_ratio + mean.pow(2) / prior_std**2 - 1.0 - torch.log(var_ratio)).sum(-1)


def prior_actor_loss(alpha: float | torch.Tensor, kl: torch.Tensor, q_min: torch.Tensor) -> torch.Tensor:
    """J_pi = E[alpha KL(pi(.|s) || p) - min_j Q_j(s, w~)]: the KL-regularised actor of
    behaviour-prior RL (Tirumala et al. 2022), in place of SAC's entropy bonus."""
    return (alpha * kl - q_min).mean()


def prior_alpha_loss(log_alpha: torch.Tensor, kl: torch.Tensor, kl_target: float) -> torch.Tensor:
    """J(alpha) = E[-alpha (KL - KL~)]: the temperature rises while the policy is farther than
    KL~ nats from its prior and falls while it is nearer (a trust region around the prior, held
    by its Lagrange multiplier, as SAC's temperature holds its target entropy)."""
    return -(log_alpha.exp() * (kl.detach() - kl_target)).mean()


def advantage(q_kept: torch.Tensor, v_next: torch.Tensor, adv_bonus: float) -> torch.Tensor:
    """A(s', w) = Q(s', w) - V(s') + v  (Eq. 3.20)."""
    return q_kept - v_next + adv_bonus


def clipped_advantage(q_judged: torch.Tensor, v_fresh: torch.Tensor, adv_bonus: float, clip: float) -> torch.Tensor:
    """A = clip(Q(s', w~) - V(s') + v, -clip |v|, clip |v|) (thesis code: clip 5), with V(s')
    the mean value of fresh options: the form in which beta does not collapse."""
    bound = clip * abs(adv_bonus)
    return (q_judged - v_fresh + adv_bonus).clamp(-bound, bound)


def bc_loss(option_mean: torch.Tensor, option_demo: torch.Tensor, half_range: torch.Tensor) -> torch.Tensor:
    """Behaviour cloning: the squared error of the policy's mean option to the demonstrated
    one, each dimension in units of the option box's half range (so x and y weigh alike),
    summed over dimensions and averaged over the batch."""
    return ((option_mean - option_demo) / half_range).pow(2).sum(-1).mean()


def spread_loss(log_std: torch.Tensor, target_std: torch.Tensor) -> torch.Tensor:
    """The squared error of the policy's log standard deviation to `target_std`'s (per
    dimension), summed over dimensions and averaged over the batch."""
    return (log_std - torch.log(target_std)).pow(2).sum(-1).mean()


def termination_loss(beta_next: torch.Tensor, adv: torch.Tensor) -> torch.Tensor:
    """E[beta(s', w) A(s', w)] (beta at the option A judges): its gradient is the termination gradient of Eq. 3.19 with the
    sign for descent, so beta falls where A > 0 (keep the option) and rises where A < 0."""
    return (beta_next * adv.detach()).mean()
