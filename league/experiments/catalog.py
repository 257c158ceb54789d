"""The thesis's studies as data: each experiment's arms, its figures and the thesis's claims.

An `Arm` is one training run's recipe (a `league start` preset with the learner's algorithm,
termination and low level); arms with the same key are one run, shared by every experiment
that names them in the same output folder (the thesis's sl-origin agent is the HRL arm of
hrl-vs-flat, the learned-beta arm of beta and the ATACOM arm of low-levels). A `Figure` is
one CSV + PNG of curves over env steps (or, for play-games, of the tournament). A `Claim`
is a sentence of the thesis that the report checks on our numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

THESIS_AGENTS = ("origin", "sl-origin", "cl-line", "sl-cl-line", "cl-r", "sl-cl-r")
"""Table 4.1's six agents, by their `league start --preset` names."""


@dataclass(frozen=True)
class Arm:
    label: str
    """Its name in the figures and tables."""
    preset: str = "sl-origin"
    algo: str = "tsac"
    beta: float | None = None
    """A fixed termination probability; None: the learned termination (the thesis's)."""
    low_level: str | None = None
    """None: the experiment's `--low-level` (ATACOM by default)."""

    @property
    def learns_termination(self) -> bool:
        """TSAC with the learned termination (the arm whose beta the beta experiment measures)."""
        return self.algo == "tsac" and self.beta is None

    def key(self, low_level: str) -> str:
        """The run's folder name: what makes two arms one run."""
        if self.algo == "sac":  # joint space: no option, termination or low level
            return f"sac-{self.preset}"
        beta = "learned" if self.beta is None else f"beta{self.beta:g}"
        return f"{self.algo}-{self.preset}-{self.low_level or low_level}-{beta}"


@dataclass(frozen=True)
class Figure:
    id: str
    """Its file name: <id>.csv and <id>.png."""
    title: str
    metrics: tuple[str, ...]
    """Panels: `report.CURVE_METRICS` names (curves) or `report.GAME_METRICS` (tournament)."""


@dataclass(frozen=True)
class Claim:
    """A thesis statement checked on the report's final values (`report.check_claim`).

    kind: "higher" (arms[0] above arms[1]), "lower", "highest" / "lowest" (arms[0] among all
    arms of the experiment), "group-higher" / "group-lower" (the mean of arms[:split] against
    arms[split:]), "each-lower" (every one of arms[:split] below every one of arms[split:]), "between" (every arm's value in [low, high]), "beats" (arms[0] outscores each
    of arms[1:] head to head), "group-beats" (each of arms[:split] outscores each of arms[split:])."""

    text: str
    metric: str
    kind: str
    arms: tuple[str, ...] = ()
    split: int = 0
    low: float = 0.0
    high: float = 0.0


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    thesis: str
    """Where in the thesis (figures, tables)."""
    arms: tuple[Arm, ...]
    figures: tuple[Figure, ...]
    claims: tuple[Claim, ...]
    tournament: bool = False
    """Play the arms' final agents and the baseline round robin (play-games)."""
    beta_histogram: bool = False
    """Measure the learned termination's beta over the final replay (beta)."""
    table: str = ""
    """The thesis's table it fills beside ours (table4_1, table4_5), if any."""

    @property
    def learned_beta_arm(self) -> Arm | None:
        """The first arm that learns its termination (None: every arm's beta is fixed)."""
        return next((a for a in self.arms if a.learns_termination), None)

    def arm(self, label: str) -> Arm:
        return next(a for a in self.arms if a.label == label)


THESIS_TABLE_4_1: dict[str, dict[str, object]] = {
    # Table 4.1: curriculum, self-learning, opponents, epochs, pre-training (the first 100
    # epochs as the origin agent).
    name: {"curriculum": "cl" in name, "self_learning": name.startswith("sl-"),
           "opponents": "updating" if name.startswith("sl-") else "fixed two", "epochs": 200,
           "pretrain": "cl" in name}
    for name in THESIS_AGENTS
}
"""The thesis's "fixed two" are the baseline and a TSAC-trained agent; ours is the baseline
alone (`league start --fixed` adds others)."""

_TRAINING = ("reward", "goals_cum", "concedes_cum")
_SIX = tuple(Arm(name, preset=name) for name in THESIS_AGENTS)
_SL = tuple(a for a in THESIS_AGENTS if a.startswith("sl-"))
_NON_SL = tuple(a for a in THESIS_AGENTS if not a.startswith("sl-"))

EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in (
    Experiment(
        "hrl-vs-flat", "TSAC on OCAD against flat SAC in joint space", "Figs. 4.5-4.6",
        arms=(Arm("TSAC (OCAD)"), Arm("flat SAC", algo="sac")),
        figures=(Figure("fig4_6", "With or without the hierarchy", _TRAINING),),
        claims=(
            Claim("the hierarchical model earns higher rewards", "reward", "higher", ("TSAC (OCAD)", "flat SAC")),
            Claim("it scores more goals", "goals_cum", "higher", ("TSAC (OCAD)", "flat SAC")),
            Claim("the flat model accumulates losses faster", "concedes_cum", "higher", ("flat SAC", "TSAC (OCAD)")),
        )),
    Experiment(
        "beta", "Fixed termination probabilities against the learned termination", "Table 4.5, Figs. 4.7-4.8",
        arms=(Arm("beta 0.1", beta=0.1), Arm("beta 0.5", beta=0.5), Arm("beta 0.9", beta=0.9), Arm("learned beta")),
        figures=(Figure("fig4_7", "Beta in the four runs", ("beta",)),
                 Figure("fig4_8", "Reward, scores, concedes and entropy", _TRAINING + ("entropy",))),
        claims=(
            Claim("beta 0.1 performs relatively poorly (lowest reward)", "reward", "lowest", ("beta 0.1",)),
            Claim("the learned beta polarises: a tenth of the states or more at each end (below 0.1, above 0.9)",
                  "beta_polarised", "between", ("learned beta",), low=0.1, high=1.0),
            Claim("its mean is close to 0.4", "beta_final_mean", "between", ("learned beta",), low=0.3, high=0.5),
            Claim("the entropy of all four approaches the target -2 (between -2 and -1)", "entropy", "between",
                  low=-2.0, high=-1.0),
        ),
        beta_histogram=True, table="table4_5"),
    Experiment(
        "curriculum", "Curriculum learning: origin against the line and reward curricula", "Fig. 4.9",
        arms=tuple(a for a in _SIX if a.label in ("origin", "cl-line", "cl-r")),
        figures=(Figure("fig4_9", "Scores and concedes in the curriculum experiment",
                        ("goals_cum", "concedes_cum", "curriculum_step")),),
        claims=(
            Claim("the origin model has the most goals", "goals_cum", "highest", ("origin",)),
            Claim("neither curriculum reaches its final step: both stay at the second", "curriculum_step", "between",
                  ("cl-line", "cl-r"), low=2, high=2),
        )),
    Experiment(
        "self-learning", "Self-learning (the pool of snapshots) against fixed opponents", "Fig. 4.10",
        arms=_SIX,
        figures=(Figure("fig4_10", "Goals and concedes in self-learning training", ("goals_cum", "concedes_cum")),),
        claims=(
            Claim("the self-learning agents score more goals", "goals_cum", "group-higher", _SL + _NON_SL, split=3),
            Claim("they concede more (a higher number of losses)", "concedes_cum", "group-higher", _SL + _NON_SL,
                  split=3),
            Claim("sl-origin accumulates losses fastest", "concedes_cum", "highest", ("sl-origin",)),
        )),
    Experiment(
        "play-games", "The six agents against the baseline and against each other", "Table 4.1, Figs. 4.11-4.13",
        arms=_SIX,
        figures=(Figure("fig4_11", "Goals and concedes against the baseline", ("goals_vs_baseline", "concedes_vs_baseline")),
                 Figure("fig4_12", "The agents against each other (goals of the row agent)", ("goal_matrix",)),
                 Figure("fig4_13", "Fault rates", ("fault_rate",))),
        claims=(
            Claim("against the baseline cl-line is the most outstanding (best goal difference)",
                  "goal_difference_vs_baseline", "highest", ("cl-line",)),
            Claim("sl-origin defends better than origin against the baseline", "concedes_vs_baseline", "lower",
                  ("sl-origin", "origin")),
            Claim("sl-cl-r defends better than cl-r against the baseline", "concedes_vs_baseline", "lower",
                  ("sl-cl-r", "cl-r")),
            Claim("sl-cl-line beats all five other agents", "goals_head_to_head", "beats",
                  ("sl-cl-line",) + tuple(a for a in THESIS_AGENTS if a != "sl-cl-line")),
            Claim("agents with SL beat those without", "goals_head_to_head", "group-beats", _SL + _NON_SL, split=3),
            Claim("cl-line has the highest fault rate", "fault_rate", "highest", ("cl-line",)),
            Claim("sl-cl-line and sl-cl-r the lowest", "fault_rate", "each-lower",
                  ("sl-cl-line", "sl-cl-r", "origin", "sl-origin", "cl-line", "cl-r"), split=2),
        ),
        tournament=True, table="table4_1"),
    Experiment(
        "low-levels", "ATACOM against CNP-B and the baseline's motor skills as the low level", "Figs. 4.3-4.4",
        arms=(Arm("ATACOM", low_level="atacom"), Arm("CNP-B", low_level="cnpb"), Arm("skills", low_level="skills")),
        figures=(Figure("low_levels", "The low levels under the same high level",
                        _TRAINING + ("violations_cum", "faults_cum")),),
        claims=(
            Claim("CNP-B breaks more constraints than ATACOM when options switch", "violations_cum", "higher",
                  ("CNP-B", "ATACOM")),
            Claim("the high level learns less well over CNP-B than over ATACOM (reward)", "reward", "higher",
                  ("ATACOM", "CNP-B")),
        )),
)}


def experiment(name: str) -> Experiment:
    try:
        return EXPERIMENTS[name]
    except KeyError:
        raise ValueError(f"unknown experiment {name!r}; experiments: {', '.join(EXPERIMENTS)}") from None
