#!/bin/bash
# Residual on the slope controller, nominal robot on terrain, 5 M steps (from the controller).
set -e
cd "$(dirname "$0")"
export MUJOCO_GL=egl
PY=/work/main/.venv/bin/python
$PY -m rollbot_gym train --algo ppo --conf ppo_terrain_residual --env-id rollbot_gym/RollbotNominalTerrain-v0 \
  --vec-env batched --nthread 1 --seed 1000 --eval-freq 250000 --eval-episodes 20 --eval-envs 10 --checkpoint-freq 1000000 \
  --out /work/runs_out/res_nominal --no-progress-bar
