"""`TsacConfig`: every setting of the TSAC learner; the defaults are thesis Table 4.4."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import torch

from agents.hierarchical.low_level import LowLevel
from agents.rl.networks import LOG_STD_MIN
from agents.tsac.option_frame import OptionFrame
from envs import constants as C
from envs.obs_layout import OBS_SIZE, OBS_SIZE_WITH_OPPONENT_EE


class EntropyBonus(enum.Enum):
    """Where the entropy bonus -alpha log pi enters the critic target.

    NEXT     (default) in the soft value of the next state: every freshly drawn option w'
             of the Monte Carlo V(s') carries -alpha log pi(w'|s') (SAC's form, thesis
             Eq. 3.9); with beta = 1 the target is exactly SAC's.
    CURRENT  literally thesis Eq. 3.4: -alpha log pi(w_t|s_t) of the stored option at s_t,
             and V(s') of Eq. 3.21 without entropy.
    NONE     nowhere: the critics learn the plain return and the regulariser acts on the actor
             alone (BRAC's policy regularisation, Wu et al. 2019, against its value penalty):
             with `PolicyPrior.ZERO_OFFSET` a temperature large enough to hold the actor near
             the prior would otherwise take ~alpha x KL / (1 - gamma) off every value.
    """

    NEXT = "next"
    CURRENT = "current"
    NONE = "none"


class Precision(enum.Enum):
    """Arithmetic of the matmuls in the update.

    FLOAT32   IEEE float32 everywhere.
    BFLOAT16  float32 tensors, but oneDNN runs the matmuls (forward and backward) on the
              CPU's AMX units with bfloat16 inputs and float32 accumulation
              (`torch.set_float32_matmul_precision("medium")`, for the update only).
              Weights, optimiser state, the critics' output layer, losses and targets stay
              float32: the same equations, ~3 significant digits in each matmul's inputs.
    """

    FLOAT32 = "float32"
    BFLOAT16 = "bfloat16"


class TsacForm(enum.Enum):
    """How the next state's value enters the critic target and the termination's advantage.

    CODE     (default) the thesis's published code (Yuheng1997/HRL_Thesis, branch `atacom`,
             `t_sac.py`). Critic target with one fresh option w' ~ pi_psi(.|s'), beta weighted
             analytically: y = r + gamma (1 - done) [(1 - beta') Q'(s', w) + beta' Q'(s', w')
             - alpha log pi(w'|s')]. Termination: V(s') is the mean of the target critics'
             minimum over `mc_samples` fresh options from pi_psi(.|s'); Q' is taken at w~, which
             keeps w with probability 1 - beta(s', w), else is a fresh option;
             A = clip(Q'(s', w~) - V(s') + v, +-`adv_clip` v); loss mean beta(s', w~) A.
             E[A] = (1 - beta)(Q'(s', w) - E_pi Q'(s', .)) + v does not vanish as beta falls.
             (The code leaves the entropy term unmasked at terminal states; here `done` masks
             the whole bracket.)
    LITERAL  thesis Eqs. 3.5, 3.20, 3.21: U = (1 - beta') Q'(s', w) + beta' V(s'), V the mean
             over `mc_samples` options from pi_Omega(.|s', w) (keep w with 1 - beta', else
             fresh); A = Q(s', w) - V(s') + v with the online critics, loss mean beta(s', w) A.
             There Q - V = beta (Q - E_pi Q): while beta is small A ~ v > 0 everywhere and
             beta collapses to 0 (measured: README).
    """

    CODE = "code"
    LITERAL = "literal"


class TerminationValue(enum.Enum):
    """How the termination's advantage A = Q'(s', w~) - V(s') + v (`TsacForm.CODE`) estimates
    V(s') = E_{w' ~ pi_psi(.|s')} min_j Q'_j(s', w').

    MONTE_CARLO  the thesis code's: the mean over `mc_samples` fresh options, batch x
                 mc_samples extra target-critic rows an update (12,800 at the thesis's 50:
                 ~7 GFLOP, most of the update).
    ANTITHETIC   the mean of the critic target's own fresh option w' = f(mu + sigma e) and its
                 mirror f(mu - sigma e): one extra target-critic row a state, no new draw. The
                 pair cancels the first-order noise of Q in e, so it estimates V about as well as
                 two independent antithetic samples (measured: sign agreement of A with the
                 50-sample estimate 0.89 against 0.58 for NETWORK; docs, "Termination: a state
                 value for V"). Where the option ends, w~ = w' and A = (Q'(w') - Q'(w'_mirror))/2
                 + v, exact for Q linear in e (it leaves out Q's curvature across the pair).
    NETWORK      a learned state value V_xi(s) (SAC's value network, Haarnoja et al. 2018),
                 regressed every update onto min Q'(s', w') of the one fresh option the critic
                 target draws anyway: an unbiased one-sample target of the same V, for one
                 small MLP's forward and backward on the batch. Unlike SAC v1's it carries no
                 entropy term: the advantage compares target-critic values, as the Monte Carlo
                 mean does. No target copy of its own either: it is regressed onto the target
                 critics, already the slow-moving values, and a second lag would only bias it.
    """

    MONTE_CARLO = "monte-carlo"
    ANTITHETIC = "antithetic"
    NETWORK = "network"


class TerminalValue(enum.Enum):
    """What an episode's end (a goal, a concede, a fault, a stuck puck) is worth beyond its
    reward in the critic target.

    ZERO     (default, thesis) nothing: the episode is the task, y = r at its end.
    PLAY_ON  the value of playing on: the rules serve again after every end, so the game
             goes on; y = r + gamma V_on, V_on the minibatch's mean value on arrival over its
             non-terminal rows (the target critics', no new state). With values below zero an
             end worth 0 is an exit — the learner faults on purpose once its values sink
             below the fault's price (README, "A recipe"); here an end costs what its reward
             says and no more.
    """

    ZERO = "zero"
    PLAY_ON = "play-on"


class PolicyPrior(enum.Enum):
    """What the actor is regularised toward.

    NONE         (default, thesis) SAC's entropy bonus -alpha log pi, its temperature tuned to
                 hold `target_entropy`.
    ZERO_OFFSET  a KL to a prior p = N(0, prior_std^2) on the pre-squash option, centred on the
                 box's centre — in the baseline frame the zero offset, the baseline's own call
                 (behaviour-prior RL; AlphaStar kept such a KL to its supervised policy). It
                 replaces the entropy term everywhere: the actor minimises alpha KL - Q, the soft
                 value of every critic target is U - alpha KL(s'), and the temperature is the
                 Lagrange multiplier that holds E[KL] at `prior_kl_target` nats. Where SAC's bonus
                 rewards spread in any box (its temperature climbing while the actor sharpens,
                 docs/experiments/skills.md), this one is zero at the prior and grows with the
                 distance from it, mean and spread alike: the actor leaves the baseline's play
                 only as far as the critic's advantage pays for.
    """

    NONE = "none"
    ZERO_OFFSET = "zero-offset"


def default_precision() -> Precision:
    """bfloat16 where the CPU has AMX tiles (oneDNN's fast bfloat16 path), else float32:
    without AMX, bfloat16 matmuls run emulated (measured 0.88 x float32's update rate on an
    AVX-512 Xeon without AMX, README "Speed")."""
    has_amx = getattr(torch.cpu, "_is_amx_tile_supported", lambda: False)()
    return Precision.BFLOAT16 if has_amx else Precision.FLOAT32


@dataclass(frozen=True)
class TsacConfig:
    obs_dim: int = OBS_SIZE
    """Observation size: thesis Table 4.3's 20 floats, or 23 with the opponent's end-effector
    appended (the 2023 challenge's observation; `league train|start --opponent-ee`)."""
    option_low: tuple[float, ...] = field(default_factory=lambda: C.GEOMETRY.option_low)
    """Lower corner of the option box: a target (x, y) on the table, robot frame (m);
    default the table's (`envs.constants.TableGeometry`, thesis code: (0.61, -0.45))."""
    option_high: tuple[float, ...] = field(default_factory=lambda: C.GEOMETRY.option_high)
    option_frame: OptionFrame = OptionFrame.TABLE
    """What an option names (`OptionFrame`): the target itself (thesis), or an offset from the
    puck or from where an incoming puck will cross the defend line (then option_low/high are
    the offset box, `OptionFrame.PUCK.option_box`)."""
    low_level: LowLevel = LowLevel.ATACOM
    """The controller the options drive (`agents.hierarchical.low_level`): ATACOM with (x, y)
    options, or CNP-B or the motor skills with [x, y, ρ, η] (then option_low/high are the
    frame's (x, y) box and the low level's `extra_box`: `option_frame.option_box(frame, LowLevel.SKILLS.extra_box)`)."""
    hidden: tuple[int, ...] = (256, 256, 256)
    """Hidden layers of the critics, the actor and the termination network (Table 4.4)."""
    gamma: float = 0.995
    tau: float = 0.003
    """Polyak rate of the target critics ("update target network weight")."""
    batch_size: int = 256
    buffer_size: int = 1_000_000
    critic_lr: float = 3e-4
    actor_lr: float = 3e-4
    alpha_lr: float = 1e-5
    termination_lr: float = 1e-5
    initial_alpha: float = 0.4
    """Initial temperature (thesis code)."""
    target_entropy: float = -2.0
    adv_bonus: float = 0.1
    """v of A = Q(s', w) - V(s') + v (Eq. 3.20): favours keeping the option when Q ~ V."""
    mc_samples: int = 50
    """Options drawn for the Monte Carlo V(s') (Eq. 3.21): fresh from pi_psi for the
    termination's advantage (`TsacForm.CODE` with `TerminationValue.MONTE_CARLO`), or from
    pi_Omega(.|s', w) (`TsacForm.LITERAL`, where V enters the critic target too)."""
    form: TsacForm = TsacForm.CODE
    termination_value: TerminationValue = TerminationValue.ANTITHETIC
    """How the termination's advantage estimates V(s') (`TerminationValue`; code form):
    default the antithetic pair of the critic target's fresh option (4.5 x the update rate of
    the thesis's estimate, its advantage's sign agreeing 89-92 % with it; docs, "Termination: a
    state value for V"); MONTE_CARLO is the thesis's mean over `mc_samples` options."""
    value_lr: float = 3e-4
    """Learning rate of the state value V_xi (`TerminationValue.NETWORK`; the critics')."""
    value_hidden: tuple[int, ...] = (64, 64)
    """Hidden layers of the state value V_xi(s). Narrower than the critics: the learned
    termination's own forward and backward already cost ~20 % of an update, and V(s), a
    function of the state alone, as wide as a critic would cost as much again (measured:
    `benchmarks/learner_update.py`)."""
    termination_every: int = 1
    """Update the termination on every k-th learner update only (TD3's delayed policy update,
    Fujimoto et al. 2018), the critic and the actor on every one; 1: every update (thesis
    Algorithm 1). With a learned termination its Monte Carlo V is most of the update's cost
    (`mc_samples` x batch critic rows), so k divides it (README, `benchmarks/learner_update.py`)."""
    adv_clip: float = 5.0
    """`TsacForm.CODE` clips the termination's advantage to +- adv_clip x adv_bonus (thesis code: 5)."""
    critic_warmup: int = 20_000
    """Env steps in the replay buffer before the critics are updated."""
    actor_warmup: int = 20_000
    termination_warmup: int = 20_000
    random_steps: int | None = None
    """Env steps acted with uniformly random options before the actor takes over (SAC's
    `learning_starts`); None: the critic warm-up."""
    termination_bias_init: float = -3.0
    """Initial bias of the sigmoid head: beta starts at sigmoid(-3) = 0.047."""
    fixed_beta: float | None = None
    """A constant termination probability (thesis termination experiment: 0.1, 0.5, 0.9);
    the termination network is then never updated. None: learn beta."""
    entropy_bonus: EntropyBonus = EntropyBonus.NEXT
    precision: Precision = field(default_factory=default_precision)
    """Matmul arithmetic of the update (`Precision`); default: bfloat16 where the CPU has AMX
    (1.2-1.7 x faster there), else float32."""
    updates_per_step: float = 1.0
    """Update-to-data ratio: gradient steps per env step (thesis: 1)."""
    n_step: int = 1
    """Rewards per critic target (`agents.rl.nstep`; thesis: 1): n > 1 sums n discounted
    rewards and bootstraps n steps later, at the option held there."""
    terminal_value: TerminalValue = TerminalValue.ZERO
    """What an episode's end is worth beyond its reward (`TerminalValue`; thesis: zero)."""
    bc_weight: float = 0.0
    """A behaviour-cloning term kept in the actor's loss on the minibatch's demonstration rows
    (TD3+BC, Fujimoto & Gu 2021): + bc_weight x mean|Q| x `losses.bc_loss`, the Q scale
    making the weight independent of the reward's; TD3+BC's alpha 2.5 is bc_weight 0.4.
    0 (thesis): none. Acts only where the learner has demonstrations."""

    prior: PolicyPrior = PolicyPrior.NONE
    """The actor's regulariser (`PolicyPrior`): SAC's entropy bonus (thesis), or a KL to a prior
    on the zero offset (baseline frame)."""
    prior_std: float | tuple[float, ...] = 0.2
    """Standard deviation of the prior before squashing (`PolicyPrior.ZERO_OFFSET`), one for
    every option entry or one per entry (x, y, ρ, η): 0.2 spreads offsets over ~0.2 of the
    box's half range, the spread that costs the baseline's skills nothing when held (measured:
    `benchmarks/skills_low_level.py --noise`). A strike's aim is far more sensitive than its
    line-up: per entry, the width can follow (docs/experiments/beat-the-teacher.md, "A prior
    as wide as the shot allows"). The behaviour-cloned start takes this spread, so the learner
    begins at the prior. No entry below the actor's least spread, exp(LOG_STD_MIN)."""
    prior_kl_target: float = 0.5
    """E[KL(pi || prior)] in nats per state that the temperature holds (`PolicyPrior.ZERO_OFFSET`):
    0.5 lets the mean of one option dimension move sqrt(2 x 0.5) = 1 prior standard deviation
    at the prior's spread."""

    def __post_init__(self) -> None:
        if len(self.option_low) != len(self.option_high) or any(h <= l for l, h in zip(self.option_low, self.option_high)):
            raise ValueError(f"option box needs low < high, got {self.option_low}, {self.option_high}")
        if not 0.0 < self.gamma < 1.0:
            raise ValueError(f"gamma must be in (0, 1), got {self.gamma}")
        if not 0.0 < self.tau <= 1.0:
            raise ValueError(f"tau must be in (0, 1], got {self.tau}")
        if self.fixed_beta is not None and not 0.0 <= self.fixed_beta <= 1.0:
            raise ValueError(f"fixed_beta must be in [0, 1], got {self.fixed_beta}")
        for name in ("batch_size", "buffer_size", "mc_samples", "obs_dim", "n_step", "termination_every"):
            if getattr(self, name) <= 0:
                raise ValueError(f"TsacConfig.{name} must be > 0, got {getattr(self, name)}")
        for name in ("critic_warmup", "actor_warmup", "termination_warmup"):
            if getattr(self, name) < 0:
                raise ValueError(f"TsacConfig.{name} must be >= 0, got {getattr(self, name)}")
        if self.random_steps is not None and self.random_steps < 0:
            raise ValueError(f"random_steps must be >= 0, got {self.random_steps}")
        if self.updates_per_step < 0:
            raise ValueError(f"updates_per_step must be >= 0, got {self.updates_per_step}")
        if self.adv_clip <= 0:
            raise ValueError(f"adv_clip must be > 0, got {self.adv_clip}")
        if self.form is TsacForm.CODE and self.fixed_beta is None and self.adv_bonus == 0:
            raise ValueError("TsacForm.CODE clips the advantage to +- adv_clip x adv_bonus: adv_bonus 0 would stop "
                             "the termination learning; give adv_bonus > 0 or use TsacForm.LITERAL")
        if self.option_frame.is_offset and not all(l < 0 < h for l, h in zip(self.option_low[:2], self.option_high[:2])):
            raise ValueError(f"an option box of offsets ({self.option_frame.value} frame) must contain 0 in (x, y), got {self.option_low}, "
                             f"{self.option_high} (OptionFrame.PUCK.option_box is the default offset box)")
        if self.option_frame is OptionFrame.BASELINE and self.low_level is not LowLevel.SKILLS:
            raise ValueError("the baseline frame's options are offsets from the baseline's skill calls: it takes "
                             f"the skills low level, not {self.low_level.value}")
        # (ATACOM's box is (x, y), or flat SAC's joint-space actions, which reuse this config.)
        if self.low_level is not LowLevel.ATACOM and self.option_dim != 2 + len(self.low_level.extra_box[0]):
            raise ValueError(f"the {self.low_level.value} low level takes {2 + len(self.low_level.extra_box[0])}-D options "
                             f"(the frame's (x, y), then its own entries: option_frame.option_box(frame, "
                             f"LowLevel.{self.low_level.name}.extra_box)), got {self.option_dim}-D")
        if self.termination_value is not TerminationValue.MONTE_CARLO and self.form is not TsacForm.CODE:
            raise ValueError(f"termination_value {self.termination_value.value!r} estimates the code form's V "
                             "(TsacForm.CODE); the literal form's V over pi_Omega enters every critic target and stays "
                             "a Monte Carlo mean (termination_value 'monte-carlo')")
        if not self.value_lr > 0:  # also NaN
            raise ValueError(f"value_lr must be > 0, got {self.value_lr}")
        if not self.bc_weight >= 0:  # also NaN
            raise ValueError(f"bc_weight must be >= 0, got {self.bc_weight}")
        if self.prior is PolicyPrior.ZERO_OFFSET:
            if self.option_frame is not OptionFrame.BASELINE:
                raise ValueError("the zero-offset prior is the baseline's own call: it takes option_frame 'baseline', "
                                 f"not {self.option_frame.value!r}")
            if self.form is not TsacForm.CODE:
                raise ValueError("the zero-offset prior replaces the code form's entropy term (TsacForm.CODE); the "
                                 "literal form's Monte Carlo V keeps SAC's entropy bonus")
        if not self.prior_kl_target > 0:  # also NaN
            raise ValueError(f"prior_kl_target must be > 0, got {self.prior_kl_target}")
        stds = self.prior_std_per_entry
        if len(stds) != self.option_dim:
            raise ValueError(f"prior_std takes one value or one per option entry ({self.option_dim}), got {len(stds)}")
        least = math.exp(LOG_STD_MIN)
        if not all(v >= least for v in stds):  # also NaN
            raise ValueError(f"prior_std must be >= exp(LOG_STD_MIN) = {least:.4f}, the actor's least spread, "
                             f"got {self.prior_std}")
        if self.initial_alpha <= 0:
            raise ValueError(f"initial_alpha must be > 0, got {self.initial_alpha}")
        for name in ("hidden", "value_hidden"):
            if not getattr(self, name) or any(h <= 0 for h in getattr(self, name)):
                raise ValueError(f"TsacConfig.{name}: hidden layers must be positive, got {getattr(self, name)}")

    @property
    def prior_std_per_entry(self) -> tuple[float, ...]:
        """`prior_std`, one value per option entry (a single value, or a list of one,
        repeated); a list of another length is returned as it is, for the check to name."""
        stds = (self.prior_std,) if isinstance(self.prior_std, (int, float)) else tuple(self.prior_std)
        return tuple(float(v) for v in stds) * (self.option_dim if len(stds) == 1 else 1)

    @property
    def observes_opponent_ee(self) -> bool:
        """Whether the policy acts on the opponent's end-effector too (obs_dim 23; other
        widths serve the math's hand-computed tests only)."""
        return self.obs_dim == OBS_SIZE_WITH_OPPONENT_EE

    @property
    def option_dim(self) -> int:
        return len(self.option_low)

    @property
    def random_option_steps(self) -> int:
        return self.critic_warmup if self.random_steps is None else self.random_steps
