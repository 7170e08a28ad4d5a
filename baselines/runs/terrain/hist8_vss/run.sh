#!/bin/bash
# From scratch: the terrain recipe with the last 8 observations (history=8), recommended robot, 10 M steps.
set -e
cd "$(dirname "$0")"
export MUJOCO_GL=egl
PY=/work/main/.venv/bin/python
$PY -m rollbot_gym train --algo ppo --conf baselines/ppo_terrain.yml --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 \
  --env-kwargs history=8 --vec-env batched --nthread 1 --seed 1000 --timesteps 10000000 --eval-freq 250000 --eval-episodes 20 \
  --eval-envs 10 --checkpoint-freq 1000000 --out /work/runs_out/hist8_vss --no-progress-bar
