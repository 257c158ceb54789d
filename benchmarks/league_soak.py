"""A league soak: `league start` for a long while under repeated faults, then a check of what it left.

    python benchmarks/league_soak.py --minutes 120 --run-dir runs/soak -- --preset fast
    python benchmarks/league_soak.py --minutes 5 --kill-every 1 --json -- --steps-per-epoch 600 --hidden 32,32

Every `--kill-every` minutes (drawn 0.5-1.5 x, seeded) one match worker is killed with
SIGKILL (Ray restarts it and the epoch goes on); once, at `--whole-kill-at` of the time, the
whole run is (the driver and every process under it), and it is resumed with `league start
--resume`. Every `--sample-every` seconds the driver's (the learner's) and the workers' memory
(RSS; a worker's mean) and open file descriptors are sampled. At the end the run is stopped with SIGTERM (a
checkpoint) and checked: every finished epoch in epochs.csv exactly once and in order, the
pool's snapshots up to the checkpointed epoch with their sha256, and the last checkpoint's
learner and replay loading. The report gives the faults, the rate in the epochs before and
after each fault, and the memory growth per hour after the first `--settle` minutes (a
least-squares slope over the mean).

Everything after `--` goes to `league start`, with `--preset sl-origin` (the thesis settings,
which the soak was measured with) unless the flags name a preset. Processes: the
soak starts the league in its own process group and ends every process it started. Ctrl-C (or
SIGTERM) ends the soak early: the run is stopped, checked and reported all the same.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

WORKER_TITLE = "ray::MatchWorker"


def _tree(proc: psutil.Process) -> list[psutil.Process]:
    try:
        return [proc, *proc.children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


def workers_of(driver: psutil.Process) -> list[psutil.Process]:
    """The match workers: Ray actors whose title names `MatchWorker`, under the driver's Ray."""
    found = []
    for proc in _tree(driver):
        try:
            if any(WORKER_TITLE in part for part in proc.cmdline()):
                found.append(proc)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return found


def _rss_fds(procs: list[psutil.Process]) -> tuple[float, int]:
    rss, fds = 0.0, 0
    for proc in procs:
        try:
            rss += proc.memory_info().rss / 2**20
            fds += proc.num_fds()
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return rss, fds


def kill_tree(driver: psutil.Process, sig: int = signal.SIGKILL) -> None:
    """`sig` to the driver and every process under it (its embedded Ray's too)."""
    procs = _tree(driver)
    for proc in procs:
        try:
            proc.send_signal(sig)
        except psutil.NoSuchProcess:
            pass
    psutil.wait_procs(procs, timeout=30)


def growth_per_hour(samples: list[dict], key: str, settle_s: float) -> float | None:
    """Least-squares slope of `key` after `settle_s`, per hour, as a share of its mean there."""
    kept = [(s["t_s"], s[key]) for s in samples if s["t_s"] >= settle_s and s[key] > 0]
    if len(kept) < 3:
        return None
    t, y = np.array(kept).T
    slope = np.polyfit(t / 3600.0, y, 1)[0]
    return float(slope / y.mean())


def check_run(run_dir: Path) -> dict:
    """Every finished epoch once and in order; the pool and the last checkpoint intact."""
    from checkpoints.files import latest_checkpoint, read_json
    from league.pool import OpponentPool

    with (run_dir / "epochs.csv").open() as f:
        epochs = [int(row["epoch"]) for row in csv.DictReader(f)]
    latest = latest_checkpoint(run_dir / "checkpoints")
    state = read_json(latest / "league.json")
    checkpointed = int(state["epoch"])
    pool = OpponentPool.load(run_dir / "pool")  # every snapshot's sha256 checked
    snapshots = sorted(int(e.id.rsplit("-e", 1)[1]) for e in pool.snapshots())
    from agents.algorithms import algorithm, checkpoint_kind

    learner = algorithm(checkpoint_kind(read_json(latest / "learner.json"))).load_learner(latest, "cpu")
    return {"epochs_logged": epochs, "epochs_once_in_order": epochs == list(range(1, len(epochs) + 1)),
            "checkpointed_epoch": checkpointed, "lost": max(checkpointed - len(epochs), 0),
            "doubled": len(epochs) - len(set(epochs)), "pool_snapshots": snapshots,
            "replay_rows": int(len(learner.buffer)), "learner_steps": int(learner.steps_seen)}


def _rates(run_dir: Path) -> list[tuple[int, float, float]]:
    """(epoch, env steps, env steps/s) of every epoch logged so far."""
    path = run_dir / "epochs.csv"
    if not path.exists():
        return []
    with path.open() as f:
        return [(int(r["epoch"]), float(r["env_steps"]), float(r["steps_per_s"])) for r in csv.DictReader(f)]


def soak(args: argparse.Namespace, league_flags: list[str]) -> dict:
    rng = random.Random(args.seed)
    run_dir = args.run_dir or Path(tempfile.mkdtemp(prefix="soak-")) / "run"
    start_cmd = [sys.executable, "-m", "league.cli", "start", "--run-dir", str(run_dir), *league_flags]
    resume_cmd = [sys.executable, "-m", "league.cli", "start", "--resume", "--run-dir", str(run_dir)]
    log = open(run_dir.parent / f"{run_dir.name}-soak.log", "ab") if run_dir.parent.exists() else subprocess.DEVNULL
    env = dict(os.environ, PYTHONUNBUFFERED="1")

    def launch(cmd):
        # Its own process group, not its own session: with the kernel's autogroup scheduling a
        # session is a CPU group of its own, and a league alone in one ran at 4-7 env steps/s
        # beside a busy process in another (its workers starved), at ~108 in the same session.
        return psutil.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, process_group=0, cwd=ROOT)

    t0 = time.monotonic()
    end_s, whole_at_s = args.minutes * 60.0, args.whole_kill_at * args.minutes * 60.0
    driver = launch(start_cmd)
    next_kill = rng.uniform(0.5, 1.5) * args.kill_every * 60.0
    next_sample, whole_done = 0.0, False
    faults, samples = [], []
    stopped_early = False
    # Ctrl-C and kill stop the soak early. Set by hand: a process started in the background
    # (`nohup ... &`) inherits SIGINT ignored, and Python then installs no handler of its own.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        try:
            while (now := time.monotonic() - t0) < end_s:
                if driver.poll() is not None:
                    raise RuntimeError(f"league start ended early (exit {driver.returncode}); see the soak log")
                if not whole_done and now >= whole_at_s:
                    epochs_before = len(_rates(run_dir))
                    kill_tree(driver)
                    faults.append({"t_s": round(now, 1), "kind": "whole run (SIGKILL)", "epochs_before": epochs_before})
                    driver = launch(resume_cmd)
                    whole_done = True
                elif now >= next_kill:
                    workers = workers_of(driver)
                    if workers:
                        victim = rng.choice(workers)
                        victim.send_signal(signal.SIGKILL)
                        faults.append({"t_s": round(now, 1), "kind": "match worker (SIGKILL)", "pid": victim.pid,
                                       "epochs_before": len(_rates(run_dir))})
                    next_kill = now + rng.uniform(0.5, 1.5) * args.kill_every * 60.0
                if now >= next_sample:
                    workers = workers_of(driver)
                    driver_rss, driver_fds = _rss_fds([driver])
                    workers_rss, workers_fds = _rss_fds(workers)
                    per = max(len(workers), 1)  # a worker's mean: a restart changes how many there are
                    samples.append({"t_s": round(now, 1), "driver_rss_mib": round(driver_rss, 1), "driver_fds": driver_fds,
                                    "workers": len(workers), "worker_rss_mib": round(workers_rss / per, 1),
                                    "worker_fds": round(workers_fds / per, 1)})
                    next_sample = now + args.sample_every
                time.sleep(1.0)
        except KeyboardInterrupt:  # stopped by hand: the run is still checked and reported
            stopped_early = True
        if driver.is_running():
            # `league start` stops on SIGTERM as on Ctrl-C (a checkpoint, then exit 130); SIGINT it
            # would ignore where it inherited SIGINT ignored (a soak started in the background).
            driver.send_signal(signal.SIGTERM)
            try:
                driver.wait(timeout=300)
            except psutil.TimeoutExpired:
                kill_tree(driver)
    finally:
        if driver.is_running():
            kill_tree(driver)
        if log is not subprocess.DEVNULL:
            log.close()
    rates = _rates(run_dir)
    for fault in faults:  # the rate of the epochs on either side of the fault
        before = [r for e, _, r in rates if e <= fault["epochs_before"]][-2:]
        after = [r for e, _, r in rates if e > fault["epochs_before"] + 1][:2]
        fault["steps_per_s_before"] = round(float(np.mean(before)), 1) if before else None
        fault["steps_per_s_after"] = round(float(np.mean(after)), 1) if after else None
    settle = args.settle * 60.0
    minutes = round((time.monotonic() - t0) / 60.0, 1)
    return {"run_dir": str(run_dir), "minutes": minutes, "stopped_early": stopped_early, "faults": faults,
            "check": check_run(run_dir),
            "memory_growth_per_hour": {key: growth_per_hour(samples, key, settle)
                                       for key in ("driver_rss_mib", "worker_rss_mib", "driver_fds", "worker_fds")},
            "first_sample_after_settle": next((s for s in samples if s["t_s"] >= settle), None),
            "last_sample": samples[-1] if samples else None, "samples": samples,
            "epochs": [{"epoch": e, "env_steps": int(s), "steps_per_s": r} for e, s, r in rates]}


def main() -> None:
    argv = sys.argv[1:]
    league_flags = argv[argv.index("--") + 1:] if "--" in argv else []
    if "--preset" not in league_flags:
        league_flags = ["--preset", "sl-origin", *league_flags]
    argv = argv[: argv.index("--")] if "--" in argv else argv
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=float, default=120.0, help="how long the league runs (default 120)")
    parser.add_argument("--kill-every", type=float, default=4.0, metavar="MIN",
                        help="minutes between worker kills, drawn 0.5-1.5 x (default 4)")
    parser.add_argument("--whole-kill-at", type=float, default=0.5, metavar="FRACTION",
                        help="when the whole run is killed and resumed, as a share of the time (default 0.5)")
    parser.add_argument("--sample-every", type=float, default=30.0, metavar="S", help="memory samples (default 30 s)")
    parser.add_argument("--settle", type=float, default=10.0, metavar="MIN",
                        help="minutes before the memory growth is fitted (default 10)")
    parser.add_argument("--run-dir", type=Path, default=None, help="the league's run dir (default: a temporary one)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the kill times and victims")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.minutes <= 0 or args.kill_every <= 0 or not 0 < args.whole_kill_at < 1:
        parser.error("--minutes and --kill-every must be > 0, --whole-kill-at in (0, 1)")
    if args.run_dir is not None and args.run_dir.exists():
        parser.error(f"--run-dir {args.run_dir} exists already; the soak starts a new run")
    if args.run_dir is not None:
        args.run_dir.parent.mkdir(parents=True, exist_ok=True)
    report = soak(args, league_flags)
    if args.json:
        print(json.dumps(report))
        return
    check = report["check"]
    print(f"soak of {report['run_dir']}: {report['minutes']:g} min"
          + (" (stopped early)" if report["stopped_early"] else "") + f", {len(report['faults'])} faults")
    for fault in report["faults"]:
        print(f"  {fault['t_s']:8.1f} s  {fault['kind']:24s} after epoch {fault['epochs_before']}: "
              f"{fault['steps_per_s_before']} -> {fault['steps_per_s_after']} env steps/s")
    print(f"epochs logged {check['epochs_logged']}, once and in order: {check['epochs_once_in_order']}; "
          f"lost {check['lost']}, doubled {check['doubled']}; last checkpoint epoch {check['checkpointed_epoch']}, "
          f"pool snapshots {check['pool_snapshots']}, replay rows {check['replay_rows']} "
          f"(the learner's env steps {check['learner_steps']})")
    first, last = report["first_sample_after_settle"], report["last_sample"]
    for key, growth in report["memory_growth_per_hour"].items():
        values = f" ({first[key]:.1f} -> {last[key]:.1f})" if first and last else ""
        print(f"  {key:16s} growth per hour after {args.settle:g} min: "
              + ("n/a (too short)" if growth is None else f"{growth:+.1%}") + values)


if __name__ == "__main__":
    main()
