"""The table's physics beside the 2023 challenge simulator's and the identified real table's.

    python benchmarks/physics_fidelity.py [--profile challenge|real-table|all] [--json]

In the env, with no agents (`envs.physics_probe`): rim bounces at 1, 2 and 3 m/s and 30, 60
and 90 degrees (90: head-on), the puck's speed out over the mallet's speed at contact for
strikes of a resting puck at 0.5, 1.0 and 1.5 m/s, free-flight decay along x and y, and the
spin a bounce gives. Each profile's medians are printed beside the two reference columns
(shared/DESIGN.md); `--json` prints, per profile, the medians under the keys
rim_normal_restitution, rim_tangential_ratio, mallet_out_in_ratio, decay_x_per_s,
decay_y_per_s and the per-case values. Then what the decay means for a game: straight shots
from the serve's range at the opponent's goal, and the speed each arrives with (`shot_cases`).
"""
from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict

import envs  # noqa: F401  (MUJOCO_GL before mujoco)
from envs import physics_probe as probe
from envs.physics import PROFILES, PhysicsProfile
from envs.sim import AirHockeySim

#: (2023 challenge simulator, measured from its trajectories, +-5 %; real table, identified).
REFERENCE = {
    "rim_normal_restitution": (0.72, 0.79),
    "rim_tangential_ratio": (0.82, 0.84),
    "mallet_out_in_ratio": (1.49, None),
    "decay_x_per_s": (0.50, 0.2125),
    "decay_y_per_s": (0.50, 0.2562),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--profile", default="all", choices=["all"] + [p.value for p in PhysicsProfile])
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args(argv)
    profiles = list(PhysicsProfile) if args.profile == "all" else [PhysicsProfile(args.profile)]
    reports, shots = {}, {}
    for profile in profiles:
        sim = AirHockeySim(physics=PROFILES[profile])
        reports[profile.value] = probe.measure(sim)
        shots[profile.value] = probe.shot_reaches(sim)
        sim.close()
    if args.json:
        print(json.dumps({name: {**r.to_json(), "shot_cases": [asdict(c) for c in shots[name]]}
                          for name, r in reports.items()}, indent=2))
        return 0
    names = list(reports)
    print(f"{'figure':24s}{'challenge sim':>15s}{'real table':>12s}" + "".join(f"{n:>13s}" for n in names))
    for key, (sim_ref, real_ref) in REFERENCE.items():
        real = f"{real_ref:12.3f}" if real_ref is not None else f"{'-':>12s}"
        print(f"{key:24s}{sim_ref:15.3f}{real}" + "".join(f"{r.summary()[key]:13.3f}" for r in reports.values()))
    for name, report in reports.items():
        print(f"\n{name}: rim bounces (speed m/s, incidence deg: normal kept, tangential kept, spin rad/s)")
        for b in report.rim:
            tangential = "   -  " if math.isnan(b.tangential_ratio) else f"{b.tangential_ratio:6.3f}"
            print(f"  {b.speed_m_s:3.1f} {b.incidence_deg:4.0f}: {b.normal_restitution:6.3f} {tangential} {b.spin_after_rad_s:7.2f}")
        print(f"{name}: strikes (commanded m/s: mallet at contact, puck out, ratio)")
        for s in report.strikes:
            print(f"  {s.commanded_m_s:3.1f}: {s.mallet_speed_m_s:6.3f} {s.puck_speed_m_s:6.3f} {s.out_in_ratio:6.3f}")
        print(f"{name}: straight shots at the goal (from x m, home's frame; speed m/s: speed at the goal, "
              f"or where it stopped)")
        for x in sorted({c.start_x_robot for c in shots[name]}):
            cells = [f"{c.speed_m_s:4.2f} -> " + (f"{c.arrival_speed_m_s:4.2f}" if c.arrival_speed_m_s is not None
                                                  else f"stop at {c.stop_x_robot:4.2f}")
                     for c in shots[name] if c.start_x_robot == x]
            print(f"  {x:4.2f}: " + "   ".join(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
