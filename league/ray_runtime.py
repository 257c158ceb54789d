"""The one way the league and the tournament start or join Ray.

`init_ray(address)` joins the cluster at `address` (or the RAY_ADDRESS variable) after
checking that something answers there (ray.init would retry for minutes), else starts an
embedded local Ray with `address="local"`, never an unrelated Ray found running on this
machine. The dashboard binds to 127.0.0.1 unless told otherwise.
"""

from __future__ import annotations

import os
import socket


class RayAddressError(RuntimeError):
    """No Ray cluster answers at the address given."""


def check_ray_address(address: str) -> None:
    """Fail fast when nothing listens at host:port ('auto' is left to Ray)."""
    if address == "auto":
        return
    host, _, port = address.removeprefix("ray://").rpartition(":")
    try:
        with socket.create_connection((host or "127.0.0.1", int(port)), timeout=3.0):
            pass
    except (OSError, ValueError):
        raise RayAddressError(f"no Ray cluster answers at {address!r} (expected host:port of a Ray head)") from None


def init_ray(address: str | None = None, num_cpus: int | None = None, dashboard: bool = True,
             dashboard_host: str = "127.0.0.1") -> str | None:
    """Join `address` (or RAY_ADDRESS), else start a local Ray (`num_cpus`, a dashboard on
    `dashboard_host` when `dashboard`); returns the dashboard's URL, if any."""
    import ray

    address = address or os.environ.get("RAY_ADDRESS")
    if address:
        check_ray_address(address)
        context = ray.init(address=address, log_to_driver=False)
    else:
        context = ray.init(address="local", num_cpus=num_cpus, include_dashboard=dashboard,
                           dashboard_host=dashboard_host, log_to_driver=False)
    url = context.dashboard_url
    return f"http://{url}" if url and not url.startswith("http") else url
