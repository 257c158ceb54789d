import os
import shutil
import tempfile

import numpy as np
import pytest

import envs  # noqa: F401  (sets MUJOCO_GL before mujoco loads)
from envs import constants as C
from envs.physics_probe import ARMS_ASIDE_Q
from envs.serve import Serve
from envs.sim import AirHockeySim

# Ray starts its workers at nice 15. Beside the other test process (pytest-xdist) they would
# get a sliver of a core and a Ray test minutes: at 0 they share the cores fairly. Every Ray
# the tests start (in-process or in a subprocess) inherits it.
os.environ.setdefault("RAY_worker_niceness", "0")


def hold_commands(arm_q: np.ndarray | None = None) -> np.ndarray:
    """(2, 2, 7): both robots hold the home pose (or `arm_q`, (2, 7))."""
    commands = np.zeros((2, 2, C.N_JOINTS))
    commands[:, 0] = C.Q_HOME if arm_q is None else arm_q
    return commands


#: Both arms turned aside (q1 = 0.6 rad) so that a puck along the centre line passes them.
ARMS_ASIDE = ARMS_ASIDE_Q


def rest_serve(x_world: float = -0.5, y_world: float = 0.0, vx: float = 0.0, vy: float = 0.0) -> Serve:
    side = "home" if x_world < 0 else "away"
    return Serve(side, np.array([x_world, y_world]), np.array([vx, vy]))


@pytest.fixture
def sim():
    s = AirHockeySim()
    yield s
    s.close()


@pytest.fixture(scope="session")
def ray_cluster():
    """The test session's one Ray: a two-node `ray.cluster_utils.Cluster` (1 CPU per node,
    2 in all), so the multi-node path is exercised; shut down at the end."""
    import ray
    from ray._common.utils import get_default_ray_temp_dir
    from ray.cluster_utils import Cluster

    # Cluster writes the head's address to <default temp dir>/ray_current_cluster whatever
    # temp_dir it is given; on a machine where no Ray has run yet that folder is missing
    # and the fixture fails with FileNotFoundError (the intermittent failure seen in CI).
    os.makedirs(get_default_ray_temp_dir(), exist_ok=True)
    # A short temp dir: Ray's socket paths live under it, and a Unix socket's path may not pass
    # 107 bytes (pytest-xdist's basetemp, /tmp/pytest-of-USER/pytest-N/popen-gwK/, is too deep).
    temp_dir = tempfile.mkdtemp(prefix="ray-", dir="/tmp")
    # Metrics reported every second (Ray's default: 10 s), so the metrics test waits less.
    cluster = Cluster(initialize_head=True, head_node_args={
        "num_cpus": 1, "include_dashboard": False, "temp_dir": temp_dir,
        "_system_config": {"metrics_report_interval_ms": 1000}})
    cluster.add_node(num_cpus=1)
    ray.init(address=cluster.address, log_to_driver=False)
    yield cluster
    ray.shutdown()
    cluster.shutdown()
    shutil.rmtree(temp_dir, ignore_errors=True)


def sizes(small, full) -> list:
    """Parametrize a test's size: `small` in the default run, `full` behind `-m slow` (the same
    behaviour checked on more play, where the default run's time would not allow it)."""
    return [pytest.param(small, id="small"), pytest.param(full, id="full", marks=pytest.mark.slow)]


SHARED_FIXTURES = {"every_experiment": "experiments", "finished_run": "bad-files", "trained_run": "benchmarks",
                   "league_run": "select"}
"""Module-scoped fixtures that cost tens of seconds: their tests share one xdist process, so
the fixture is built once (each process would build its own)."""


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (`--dist loadgroup`), the tests that start or join a Ray run on one
    worker, one after another: two Rays started side by side on one machine can pick the same
    port, and each already spreads over the cores. The users of a shared fixture run together."""
    for item in items:
        names = getattr(item, "fixturenames", ())
        if "ray_cluster" in names or "_ray" in item.name:
            item.add_marker(pytest.mark.xdist_group("ray"))
        else:
            for fixture, group in SHARED_FIXTURES.items():
                if fixture in names:
                    item.add_marker(pytest.mark.xdist_group(group))
