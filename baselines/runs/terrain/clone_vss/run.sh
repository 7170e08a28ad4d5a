#!/bin/bash
# DAgger from the slope controller (history 8), then PPO fine-tuning 5 M steps (from the controller).
set -e
cd "$(dirname "$0")"
export MUJOCO_GL=egl
PY=/work/main/.venv/bin/python
$PY -m rollbot_gym clone --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 --conf baselines/ppo_terrain.yml \
  --env-kwargs history=8 --hyperparams learning_rate=0.0001 "policy_kwargs=dict(log_std_init=-3.0, net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh)" \
  --rounds 3 --steps 600 --epochs 10 --seed 1000 --nthread 1 --out /work/runs_out/clone_vss --name cloned
$PY -m rollbot_gym train --algo ppo --conf baselines/ppo_terrain.yml --env-id rollbot_gym/RollbotVSSLockingTerrain-v0 \
  --env-kwargs history=8 --vec-env batched --nthread 1 --seed 1000 --resume /work/runs_out/clone_vss/cloned.zip --timesteps 5000000 \
  --eval-freq 250000 --eval-episodes 20 --eval-envs 10 --checkpoint-freq 1000000 --out /work/runs_out/clone_vss/ft --no-progress-bar
