# A Ray cluster for the league: one head, two workers and the league driver, all from the
# project's image. Token authentication is on: every service reads RAY_AUTH_MODE and
# RAY_AUTH_TOKEN from .env.ray (not committed; make it with
#   printf 'RAY_AUTH_MODE=token\nRAY_AUTH_TOKEN=%s\n' "$(openssl rand -hex 32)" > .env.ray
# ). The dashboard is published on the host's 127.0.0.1 only.
#
#   docker compose up -d ray-head ray-worker-1 ray-worker-2
#   docker compose run --rm league          # league start --address ray-head:6379
#   docker compose down

x-league-node: &league-node
  image: airhockey-league:0.1.0
  build: .
  env_file: .env.ray
  shm_size: "2gb"  # Ray's object store lives in /dev/shm
  volumes:
    - ./runs:/app/runs

services:
  ray-head:
    <<: *league-node
    command: >-
      ray start --head --port=6379 --dashboard-host=0.0.0.0 --dashboard-port=8265 --num-cpus=0 --block
    ports:
      - "127.0.0.1:8265:8265"

  ray-worker-1:
    <<: *league-node
    command: ray start --address=ray-head:6379 --block
    depends_on: [ray-head]

  ray-worker-2:
    <<: *league-node
    command: ray start --address=ray-head:6379 --block
    depends_on: [ray-head]

  league:
    <<: *league-node
    command: >-
      league start --pool-size 4 --workers 2 --address ray-head:6379 --run-dir runs/league
    depends_on: [ray-head, ray-worker-1, ray-worker-2]
    profiles: ["league"]
