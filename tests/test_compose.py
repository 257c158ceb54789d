"""docker-compose.yml and the Dockerfile, checked as files (no Docker engine runs here)."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def compose() -> dict:
    return yaml.safe_load((ROOT / "docker-compose.yml").read_text())


def pyproject_pin(package: str) -> str:
    text = (ROOT / "pyproject.toml").read_text()
    match = re.search(rf'"{re.escape(package)}[^"]*==([0-9.]+)"', text)
    assert match, f"{package} is not pinned in pyproject.toml"
    return match.group(1)


def test_every_service_shares_the_image_auth_and_shm():
    services = compose()["services"]
    assert set(services) == {"ray-head", "ray-worker-1", "ray-worker-2", "league"}
    images = {s["image"] for s in services.values()}
    assert len(images) == 1
    for name, service in services.items():
        assert service["env_file"] == ".env.ray", name
        assert service["shm_size"], name
        assert service["build"] == ".", name


def test_dashboard_is_published_on_localhost_only():
    services = compose()["services"]
    published = [p for s in services.values() for p in s.get("ports", [])]
    assert published == ["127.0.0.1:8265:8265"]
    assert "--dashboard-host=0.0.0.0" in services["ray-head"]["command"]  # inside the container only


def test_workers_and_league_join_the_head():
    services = compose()["services"]
    for name in ("ray-worker-1", "ray-worker-2"):
        assert "--address=ray-head:6379" in services[name]["command"]
    assert "league start" in services["league"]["command"]
    assert "--address ray-head:6379" in services["league"]["command"]
    assert "--port=6379" in services["ray-head"]["command"]


def test_dockerfile_matches_pyproject_versions():
    dockerfile = (ROOT / "Dockerfile").read_text()
    python = re.search(r"^FROM python:([0-9.]+)", dockerfile, re.M).group(1)
    requires = re.search(r'requires-python = ">=([0-9.]+)', (ROOT / "pyproject.toml").read_text()).group(1)
    assert python == requires == "3.11"
    torch = re.search(r"torch==([0-9.]+)", dockerfile).group(1)
    assert torch == "2.13.0"  # inside pyproject's torch>=2.3,<2.14
    assert "pip install --no-cache-dir ." in dockerfile  # Ray comes from pyproject: ray[...]==
    assert pyproject_pin("ray[rllib,default]") == "2.61.0"
    import ray

    assert ray.__version__ == pyproject_pin("ray[rllib,default]")


def test_the_token_file_is_not_committed():
    assert ".env.ray" in (ROOT / ".gitignore").read_text().split()
