"""The persistent opponent pool of a league run (thesis §3.5, "opponent list").

On disk, in `RUN_DIR/pool/`:
    manifest.json        {"version", "pool_size", "entries": [...], "win_rates": {...}},
                         written atomically (temp file + fsync + rename)
    snapshot-eNNNN/      one learner snapshot: policy.safetensors + policy.json

Entries (`PoolEntry`): {id, kind: baseline | fixed | snapshot | external, epoch, created,
sha256 of the weights, path (relative to the pool folder; none for a built-in agent), parent}.
The baseline is permanent, and so are the `fixed` opponents a run names beside it (built-in
or zoo agents by name: an opponent ladder such as baseline-weak and hold); a fixed opponent
named by a path (another run's policy, e.g. an exploiter's `RUN_DIR/selected`) is an
`external` entry: its policy is copied into the pool (`external-NN/`, sha256 recorded), so
the run plays the weights it started with while the source's run goes on (its `best` and
`selected` change) and a resume checks them like a snapshot's. A snapshot
of the learner joins at the end of each epoch and at most `pool_size` snapshots are kept (the
oldest evicted, never a permanent entry).

Opponent sampling per episode: uniform over the entries (thesis), or prioritised fictitious
self-play (AlphaStar): weight f(P[learner beats opponent]) with f_hard(x) = (1 - x)^2 or
f_var(x) = x (1 - x), P from a decayed win-rate table kept in the manifest, read with a
few pseudo-games at P = 0.5 added (the league's `win_rate_prior_games`; an opponent not met
yet counts as P = 0.5). A draw counts half a win.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
import shutil
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from checkpoints.files import (CheckpointError, atomic_write_bytes, atomic_write_json, read_checked_bytes, read_json,
                              sha256_file)

MANIFEST = "manifest.json"
BASELINE_ID = "baseline"


class PoolError(RuntimeError):
    """The pool on disk is missing, corrupted or inconsistent."""


class Sampling(enum.Enum):
    UNIFORM = "uniform"
    PFSP_HARD = "pfsp-hard"
    PFSP_VAR = "pfsp-var"


class WinBy(enum.Enum):
    """What counts as beating an opponent in an episode, for the win rates PFSP reads."""

    RESULT = "result"
    """A goal or the opponent's fault wins, a conceded goal or our fault loses, else a draw
    (half a win; AlphaStar's)."""
    GOALS = "goals"
    """Only more goals scored than conceded win; draws, faults and losses count 0. An
    opponent the learner only pushes the puck past (`hold` faults) or plays 0:0 keeps its
    weight until the learner scores against it."""


def episode_score(goals: int, concedes: int, faults: int, opponent_faults: int, win_by: WinBy) -> float:
    """An episode's score for the win-rate table (1 win, 0.5 draw, 0 loss)."""
    if win_by is WinBy.GOALS:
        return 1.0 if goals > concedes else 0.0
    if goals > concedes or opponent_faults > faults:
        return 1.0
    if concedes > goals or faults > opponent_faults:
        return 0.0
    return 0.5


@dataclass(frozen=True)
class PoolEntry:
    id: str
    kind: str
    """baseline | fixed | snapshot | external"""
    epoch: int | None = None
    created: float = 0.0
    """Unix time."""
    sha256: str | None = None
    path: str | None = None
    """Folder relative to the pool folder (None: a built-in agent)."""
    parent: str | None = None
    """The entry this one was trained from (the previous snapshot), if any."""


@dataclass(frozen=True)
class WinRate:
    wins: float = 0.0
    games: float = 0.0

    def rate(self, prior_games: float = 0.0) -> float:
        """The (decayed) share of wins, with `prior_games` pseudo-games at 0.5 added: one
        lucky episode does not make an opponent beaten (P = 1, PFSP-hard weight 0, never
        drawn again)."""
        games = self.games + prior_games
        return (self.wins + 0.5 * prior_games) / games if games > 0 else 0.5


#: The weight of an opponent the learner beats with probability x, per sampling rule
#: (AlphaStar's PFSP weightings besides uniform). A new rule: a `Sampling` member and a line here.
SAMPLING_WEIGHTS: dict[Sampling, Callable[[float], float]] = {
    Sampling.UNIFORM: lambda x: 1.0,
    Sampling.PFSP_HARD: lambda x: (1.0 - x) ** 2,
    Sampling.PFSP_VAR: lambda x: x * (1.0 - x),
}


def pfsp_weight(win_rate: float, sampling: Sampling) -> float:
    return SAMPLING_WEIGHTS[sampling](float(win_rate))


def sampling_probabilities(rates: list[float], sampling: Sampling, floors: list[float] | None = None) -> np.ndarray:
    """Normalised weights; all-zero weights (every opponent always beaten or never) fall
    back to uniform, so sampling never stops. `floors` (summing to at most 1) are shares
    each opponent gets whatever its weight; the rest of the draw follows the weights."""
    weights = np.array([pfsp_weight(r, sampling) for r in rates], dtype=float)
    total = weights.sum()
    probs = np.full(len(rates), 1.0 / len(rates)) if total <= 0 else weights / total
    if floors is None:
        return probs
    floors = np.asarray(floors, dtype=float)
    if floors.shape != probs.shape or (floors < 0).any() or floors.sum() > 1.0 + 1e-9:
        raise ValueError(f"floors must be one share >= 0 per opponent, summing to at most 1, got {floors.tolist()}")
    return floors + (1.0 - floors.sum()) * probs


@dataclass(frozen=True)
class PoolState:
    pool_size: int
    entries: tuple[PoolEntry, ...]
    win_rates: dict[str, WinRate] = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"version": 1, "pool_size": self.pool_size, "entries": [asdict(e) for e in self.entries],
                "win_rates": {k: asdict(v) for k, v in self.win_rates.items()}}

    @classmethod
    def from_json(cls, obj: dict, where: str) -> PoolState:
        try:
            entries = tuple(PoolEntry(**e) for e in obj["entries"])
            win_rates = {k: WinRate(**v) for k, v in obj.get("win_rates", {}).items()}
            state = cls(int(obj["pool_size"]), entries, win_rates)
        except (KeyError, TypeError, ValueError) as exc:
            raise PoolError(f"{where} is not a valid pool manifest ({exc})") from None
        if not any(e.kind == "baseline" for e in state.entries):
            raise PoolError(f"{where} has no baseline entry")
        if len({e.id for e in state.entries}) != len(state.entries):
            raise PoolError(f"{where} has duplicate entry ids")
        return state


def _policy_to_copy(source: Path) -> tuple[bytes, dict]:
    """The weights of the acting policy at `source` (a policy folder, checkpoint or run
    directory, `agents.learned.resolve_checkpoint`), checked against the sha256 its JSON
    records, and the pool snapshot's `policy.json` for them. A missing or broken source is a
    `PoolError` naming it."""
    from agents.algorithms import checkpoint_kind
    from agents.learned import resolve_checkpoint
    from agents.tsac.policy import policy_meta

    try:
        meta, state = policy_meta(resolve_checkpoint(source))
        sha = state["policy"]["sha256"]
        weights = read_checked_bytes(meta.parent / state["policy"]["file"], sha)
        policy = {"kind": checkpoint_kind(state), "config": state["config"],
                  "policy": {"file": "policy.safetensors", "sha256": sha}}
    except (CheckpointError, KeyError, TypeError, OSError) as exc:
        raise PoolError(f"fixed opponent {str(source)!r} is not a policy this pool can copy ({exc})") from None
    return weights, policy


def check_fixed(name: str) -> None:
    """A `ValueError` unless `name` is a known agent or a policy the pool can copy (checked
    before a run writes anything)."""
    from agents.registry import check_agent_name, is_named_agent

    check_agent_name(name)  # an unknown name lists the known ones
    if not is_named_agent(name):
        try:
            _policy_to_copy(Path(name))
        except PoolError as exc:
            raise ValueError(str(exc)) from None


def copy_policy(source: Path, target: Path) -> str:
    """Copy the acting policy of `source` into `target` as a pool snapshot folder
    (`policy.safetensors` + `policy.json`), staged beside it and renamed; returns its sha256."""
    from agents.tsac.policy import POLICY_JSON

    weights, policy = _policy_to_copy(source)
    staged = target.with_name(target.name + ".new")
    shutil.rmtree(staged, ignore_errors=True)
    staged.mkdir(parents=True)
    atomic_write_bytes(staged / "policy.safetensors", weights)
    atomic_write_json(staged / POLICY_JSON, policy)
    shutil.rmtree(target, ignore_errors=True)  # left by a create killed before its manifest
    staged.rename(target)
    return policy["policy"]["sha256"]


class OpponentPool:
    def __init__(self, folder: Path, state: PoolState) -> None:
        self.folder = Path(folder)
        self.state = state

    # ------------------------------------------------------------------ creation
    @classmethod
    def create(cls, folder: Path, pool_size: int, fixed: tuple[str, ...] = (BASELINE_ID,)) -> OpponentPool:
        """A new pool of the permanent `fixed` opponents (agent names; the baseline first and
        always among them) and room for `pool_size` snapshots."""
        if pool_size <= 0:
            raise ValueError(f"pool size must be > 0, got {pool_size}")
        folder = Path(folder)
        if (folder / MANIFEST).exists():
            raise FileExistsError(f"{folder / MANIFEST} exists already")
        from agents.registry import is_named_agent

        names = (BASELINE_ID, *(n for n in dict.fromkeys(fixed) if n != BASELINE_ID))
        now = time.time()
        entries, n_external = [], 0
        for name in names:
            if name == BASELINE_ID:
                entries.append(PoolEntry(name, "baseline", created=now))
            elif is_named_agent(name):
                entries.append(PoolEntry(name, "fixed", created=now))
            else:
                n_external += 1
                rel = f"external-{n_external:02d}"
                sha = copy_policy(Path(name), folder / rel)
                entries.append(PoolEntry(name, "external", created=now, sha256=sha, path=rel))
        pool = cls(folder, PoolState(pool_size, tuple(entries)))
        pool.write()
        return pool

    @classmethod
    def load(cls, folder: Path) -> OpponentPool:
        folder = Path(folder)
        path = folder / MANIFEST
        if not path.is_file():
            raise PoolError(f"no pool manifest at {path}")
        try:
            obj = read_json(path)
        except CheckpointError as exc:
            raise PoolError(str(exc)) from None
        pool = cls(folder, PoolState.from_json(obj, str(path)))
        pool.verify()
        return pool

    def verify(self) -> None:
        """Every snapshot's weights exist and match the recorded sha256."""
        for entry in self.state.entries:
            if entry.path is None:
                continue
            weights = self.folder / entry.path / "policy.safetensors"
            if not weights.is_file():
                raise PoolError(f"pool entry {entry.id}: {weights} is missing")
            if entry.sha256 and sha256_file(weights) != entry.sha256:
                raise PoolError(f"pool entry {entry.id}: {weights} does not match its sha256")

    def write(self) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_write_json(self.folder / MANIFEST, self.state.to_json())

    # ------------------------------------------------------------------ content
    @property
    def entries(self) -> tuple[PoolEntry, ...]:
        return self.state.entries

    def entry(self, entry_id: str) -> PoolEntry:
        for e in self.state.entries:
            if e.id == entry_id:
                return e
        raise KeyError(f"no pool entry {entry_id!r}; entries: {[e.id for e in self.state.entries]}")

    def snapshots(self) -> list[PoolEntry]:
        return [e for e in self.state.entries if e.kind == "snapshot"]

    def agent_path(self, entry: PoolEntry) -> Path | None:
        return None if entry.path is None else self.folder / entry.path

    def with_snapshot(self, epoch: int, write_weights) -> tuple[PoolState, list[PoolEntry]]:
        """The state after adding the snapshot of `epoch` (weights written by
        `write_weights(folder) -> sha256`) and evicting the oldest beyond `pool_size`;
        returns (new state, evicted entries). The manifest is not written: the caller
        records the new state in its checkpoint first, then calls `commit`."""
        entry_id = f"snapshot-e{epoch:04d}"
        rel = entry_id
        target = self.folder / rel
        if target.exists():
            shutil.rmtree(target)  # left by a run killed before it recorded this snapshot
        sha = write_weights(target)
        previous = self.snapshots()
        entry = PoolEntry(entry_id, "snapshot", epoch=epoch, created=time.time(), sha256=sha, path=rel,
                          parent=previous[-1].id if previous else None)
        entries = [e for e in self.state.entries if e.id != entry_id] + [entry]
        snaps = [e for e in entries if e.kind == "snapshot"]
        evicted = snaps[: max(len(snaps) - self.state.pool_size, 0)]
        keep = [e for e in entries if e not in evicted]
        rates = {k: v for k, v in self.state.win_rates.items() if k not in {e.id for e in evicted}}
        return replace(self.state, entries=tuple(keep), win_rates=rates), evicted

    def commit(self, state: PoolState) -> None:
        """Make `state` the pool: write the manifest, then delete unreferenced snapshot folders."""
        self.state = state
        self.write()
        self.remove_unreferenced()

    def remove_unreferenced(self) -> None:
        referenced = {e.path for e in self.state.entries if e.path}
        for folder in self.folder.glob("snapshot-e*"):
            if folder.is_dir() and folder.name not in referenced:
                shutil.rmtree(folder, ignore_errors=True)

    # ------------------------------------------------------------------ sampling
    def win_rate(self, entry_id: str, prior_games: float = 0.0) -> float:
        return self.state.win_rates.get(entry_id, WinRate()).rate(prior_games)

    def probabilities(self, sampling: Sampling, candidates: list[PoolEntry] | None = None,
                      prior_games: float = 0.0, permanent_share: float = 0.0) -> np.ndarray:
        """P(draw) per entry: `sampling`'s weights, with every permanent entry (not a
        snapshot) drawn at least `permanent_share` of the time."""
        entries = list(candidates if candidates is not None else self.state.entries)
        floors = [0.0 if e.kind == "snapshot" else permanent_share for e in entries]
        return sampling_probabilities([self.win_rate(e.id, prior_games) for e in entries], sampling, floors)

    def sample(self, rng: np.random.Generator, sampling: Sampling, candidates: list[PoolEntry] | None = None,
               prior_games: float = 0.0, permanent_share: float = 0.0) -> PoolEntry:
        entries = list(candidates if candidates is not None else self.state.entries)
        probs = self.probabilities(sampling, entries, prior_games, permanent_share)
        return entries[int(rng.choice(len(entries), p=probs))]

    def record(self, entry_id: str, score: float, decay: float) -> None:
        """A finished episode against `entry_id`: score 1 win, 0.5 draw, 0 loss. Older
        results are discounted by `decay` per new result (in memory; the league writes the
        manifest at its checkpoints)."""
        old = self.state.win_rates.get(entry_id, WinRate())
        rates = dict(self.state.win_rates)
        rates[entry_id] = WinRate(decay * old.wins + score, decay * old.games + 1.0)
        self.state = replace(self.state, win_rates=rates)

    def table(self) -> str:
        lines = [f"{'id':16s} {'kind':9s} {'epoch':>5s} {'P(win)':>7s} {'games':>6s}  sha256        created"]
        for e in self.state.entries:
            wr = self.state.win_rates.get(e.id, WinRate())
            created = time.strftime("%Y-%m-%d %H:%M", time.localtime(e.created)) if e.created else "-"
            lines.append(f"{e.id:16s} {e.kind:9s} {'-' if e.epoch is None else e.epoch:>5} {wr.rate():7.2f} "
                         f"{wr.games:6.1f}  {(e.sha256 or '-')[:12]:12s}  {created}")
        return "\n".join(lines)
