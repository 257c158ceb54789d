# The league's image: the project on Python 3.11 with the CPU build of torch, for the Ray
# head, the Ray workers and the league driver alike (docker-compose.yml).
FROM python:3.11-slim

# EGL (offscreen rendering) and OpenMP (torch) from Debian.
RUN apt-get update \
    && apt-get install -y --no-install-recommends libegl1 libgl1 libgomp1 \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /app
# torch first, from PyTorch's CPU index: PyPI's wheel of the same version is a CUDA build
# of several GB. The version is the one pyproject.toml's bound admits.
RUN pip install --no-cache-dir torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu

COPY pyproject.toml README.md ./
COPY envs ./envs
COPY controllers ./controllers
COPY agents ./agents
COPY league ./league
RUN pip install --no-cache-dir .

ENV MUJOCO_GL=egl OPENBLAS_NUM_THREADS=1
