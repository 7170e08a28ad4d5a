#!/bin/bash
# From scratch: the plain terrain recipe (baselines/ppo_terrain.yml), recommended robot, 5 M steps.
set -e
cd "$(dirname "$0")"
export MUJOCO_GL=egl
PY=/work/main/.venv/bin/python
$PY -m rollbot_gym train --algo ppo --conf baselines/ppo_terrain.yml --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 \
  --vec-env batched --nthread 1 --seed 1000 --timesteps 5000000 --eval-freq 250000 --eval-episodes 20 --eval-envs 10 \
  --checkpoint-freq 1000000 --out /work/runs_out/plain_vss --no-progress-bar
# ...then on to 10 M steps, as the other from-scratch rows (the curve goes on in the same folder).
$PY -m rollbot_gym train --algo ppo --conf baselines/ppo_terrain.yml --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 \
  --vec-env batched --nthread 1 --seed 1000 --resume /work/runs_out/plain_vss/ppo_vsslockingterrain_line.zip --timesteps 5000000 \
  --eval-freq 250000 --eval-episodes 20 --eval-envs 10 --checkpoint-freq 1000000 --out /work/runs_out/plain_vss --no-progress-bar
