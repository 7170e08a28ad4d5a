# Tables of training runs, read off their committed learning curves and written into
# docs/results/learning.md by `rollbot-gym curves table --readme docs/results/learning.md`.
# Each section: the curve metrics a cell shows, the steps of the columns, and one row per run
# (a label, and the run's curve: the evaluation log of `rollbot-gym train`). A residual run's row may
# add `zero_action`: the sidecar whose env and wrapper it ran on, wrapper overrides, and the
# evaluation seed (the run's seed + 10000), to simulate the controller alone on its episodes.

reward-comparison:
  metrics: [success, tracking_rms]
  steps: [500000, 1000000]
  rows:
    - label: "`-v1` (kernel + distance + velocity + energy), 32 robots × 128 steps (the first shipped agent)"
      curve: baselines/runs/ppo_nominal_line_32x128/ppo_nominal_line_curve.csv
    - label: "`-v1` without the velocity term (`velocity_weight=0`)"
      curve: baselines/runs/ppo_nominal_line_novel/ppo_nominal_line_curve.csv
    - label: "`-v1`, minibatches of 1024 for 5 epochs"
      curve: baselines/curves/comparison/v1_batch1024_5epochs_curve.csv
    - label: "`-v1` without the velocity term, minibatches of 1024 for 5 epochs"
      curve: baselines/curves/comparison/v1_no_velocity_batch1024_5epochs_curve.csv

residual-runs:
  metrics: [energy_per_m]
  steps: [50000, 100000, 200000, 300000, 400000, 500000]
  rows:
    - label: "on `f` = 1, energy weighted 30 /J, lr 3e-4, `log_std_init` −2 (first attempt)"
      curve: baselines/runs/ppo_residual_vsslocking_line/ppo_residual_vsslocking_line_curve.csv
      zero_action: {sidecar: baselines/runs/ppo_residual_vsslocking_f09/ppo_residual_vsslocking_line.yml, eval_seed: 11000, wrapper_kwargs: {support_fraction: 1.0}}
    - label: "on `f` = 0.9 (the file's section now): lr 1e-4, `log_std_init` −3"
      curve: baselines/runs/ppo_residual_vsslocking_f09/ppo_residual_vsslocking_line_curve.csv
      zero_action: {sidecar: baselines/runs/ppo_residual_vsslocking_f09/ppo_residual_vsslocking_line.yml, eval_seed: 11000}
    - label: "the same, energy weighted 100 /J, lr 3e-5 (`--env-kwargs energy_weight=100 --hyperparams learning_rate=3e-5`), stopped"
      curve: baselines/runs/ppo_residual_vsslocking_f09_w100/ppo_residual_vsslocking_line_curve.csv
      zero_action: {sidecar: baselines/runs/ppo_residual_vsslocking_f09/ppo_residual_vsslocking_line.yml, eval_seed: 11000}
    - label: "the same as row 2 with gSDE (`--hyperparams use_sde=true sde_sample_freq=-1`, `log_std_init` −5), stopped"
      curve: baselines/runs/ppo_residual_vsslocking_f09_sde/ppo_residual_vsslocking_line_curve.csv
      zero_action: {sidecar: baselines/runs/ppo_residual_vsslocking_f09/ppo_residual_vsslocking_line.yml, eval_seed: 11000}
    - label: "on `share` (VSS, 200 N/m, direct drive), energy weighted 10 /J, lr 1e-4, `log_std_init` −3 (item 5)"
      curve: baselines/runs/ppo_residual_vss_share200/ppo_residual_vss_line_curve.csv
      zero_action: {sidecar: baselines/runs/ppo_residual_vss_share200/ppo_residual_vss_line.yml, eval_seed: 11000}

spring-learning:
  metrics: [success, tracking_rms, energy_per_m]
  steps: [1000000, 2000000, 3000000, 5000000, 10000000]
  rows:
    - label: "`ppo.yml` as it is (energy 1 /J)"
      curve: baselines/runs/ppo_vsslocking_line_plain/ppo_vsslocking_line_curve.csv
    - label: "gSDE (`--hyperparams use_sde=True sde_sample_freq=-1`, `log_std_init` −3), stopped"
      curve: baselines/runs/ppo_vsslocking_line_sde/ppo_vsslocking_line_curve.csv
    - label: "potential-based shaping of the holding power, horizon 1 s (`VecHoldingShaping`)"
      curve: baselines/runs/ppo_vsslocking_line_shaping/ppo_vsslocking_line_curve.csv
    - label: "holding power charged again at 10 /J (`VecHoldingCost`): the recipe, shipped as `ppo_vsslocking_line`"
      curve: baselines/agents/ppo_vsslocking_line_curve.csv
    - label: "the recipe, training seed 2000"
      curve: baselines/runs/ppo_vsslocking_line_seed2000/ppo_vsslocking_line_curve.csv
    - label: "holding power charged again at 30 /J"
      curve: baselines/runs/ppo_vsslocking_line_hold30/ppo_vsslocking_line_curve.csv
    - label: "the recipe on `RollbotVSS-v1`, 200 N/m, direct drive: shipped as `ppo_vss200_line`"
      curve: baselines/agents/ppo_vss200_line_curve.csv
    - label: "the recipe on `RollbotVSSLocking-v2`, 1600 N/m, self-locking (the recommended robot), alone: shipped as `ppo_vsslocking_v2_line`"
      curve: baselines/agents/ppo_vsslocking_v2_line_curve.csv

bases-only:
  metrics: [energy_per_m]
  steps: [50000, 100000, 150000]
  rows:
    - label: "potential-based shaping of the holding power, horizon 1 s, stopped"
      curve: baselines/runs/bases_only_shaping/ppo_residual_vsslocking_line_curve.csv
    - label: "holding power charged again at 10 /J, stopped"
      curve: baselines/runs/bases_only_holding/ppo_residual_vsslocking_line_curve.csv

# SBX's PPO on the nominal line from scratch, ppo.yml's settings but for the robots x steps
# per update and the minibatch (--n-envs N --hyperparams n_steps=S batch_size=B; 4096 samples an
# update), --eval-envs 10, tuning seeds 7000 and 8000; two runs side by side on the 2 cores, so the
# steps count, not the time. Runs stopped at their first evaluation at 90 % success, or by hand.
learning-recipes:
  metrics: [success, tracking_rms]
  steps: [400000, 800000, 1200000, 1600000, 2000000]
  rows:
    - label: "32 robots x 128 steps, minibatch 256 (the file before), seed 7000: under 90 % at 1.4 M, stopped"
      curve: baselines/runs/learning_recipes/r032x128_mb256_seed7000_curve.csv
    - label: "128 x 32, minibatch 1024, seed 7000: 90 % at 1.6 M"
      curve: baselines/runs/learning_recipes/r128x32_mb1024_seed7000_curve.csv
    - label: "128 x 32, minibatch 1024, seed 8000: 90 % at 1.8 M"
      curve: baselines/runs/learning_recipes/r128x32_mb1024_seed8000_curve.csv
    - label: "128 x 32, minibatch 1024, learning rate 6e-4, seed 7000: under 90 % at 2.1 M, stopped"
      curve: baselines/runs/learning_recipes/r128x32_mb1024_lr6e-4_seed7000_curve.csv
    - label: "128 x 32, minibatch 1024, 5 epochs, seed 7000: under 90 % at 1.3 M, stopped"
      curve: baselines/runs/learning_recipes/r128x32_mb1024_5epochs_seed7000_curve.csv
    - label: "256 x 16, minibatch 1024, seed 7000: 90 % at 1.1 M"
      curve: baselines/runs/learning_recipes/r256x16_mb1024_seed7000_curve.csv
    - label: "256 x 16, minibatch 1024, seed 8000: under 90 % at 0.9 M, stopped"
      curve: baselines/runs/learning_recipes/r256x16_mb1024_seed8000_curve.csv
    - label: "512 x 8, minibatch 1024 (the file now), seed 7000: 90 % at 0.8 M"
      curve: baselines/runs/learning_recipes/r512x8_mb1024_seed7000_curve.csv
    - label: "512 x 8, minibatch 1024 (the file now), seed 8000: 90 % at 1.2 M"
      curve: baselines/runs/learning_recipes/r512x8_mb1024_seed8000_curve.csv
    - label: "1024 x 4, minibatch 1024, seed 7000: 90 % at 0.79 M"
      curve: baselines/runs/learning_recipes/r1024x4_mb1024_seed7000_curve.csv

# The optimum study (issue 33): levers toward the analytic optimum on the recommended robot,
# RollbotVSSLocking-v2, line task, seed 1000, each from scratch with the holding cost of the spring
# recipe (VecHoldingCost 10 /J); SBX PPO with 512 robots x 8 steps (minibatch 1024) unless the
# label says otherwise; two runs side by side on the 2 cores. Each run's command is in
# baselines/runs/optimum/README.md, its sidecar beside its curve.
optimum-study:
  page: docs/results/optimum.md
  metrics: [success, tracking_rms, tracking_max, energy_per_m]
  steps: [1000000, 2000000, 5000000, 10000000, 20000000]
  rows:
    - label: "SB3 PPO, 32 robots x 128 steps (the shipped `ppo_vsslocking_v2_line`)"
      curve: baselines/agents/ppo_vsslocking_v2_line_curve.csv
    - label: "SBX PPO, 512 x 8 (the base of the levers below)"
      curve: baselines/runs/optimum/base/base_curve.csv
    - label: "base actions set the spring's extension (`--env-kwargs base_action=extension`)"
      curve: baselines/runs/optimum/ext/ext_curve.csv
    - label: "a second, 5 mm tracking kernel in training (`VecTrackingKernel`, weight 1)"
      curve: baselines/runs/optimum/kern/kern_curve.csv
    - label: "lower initial exploration noise, `log_std_init` −2 (−1 above)"
      curve: baselines/runs/optimum/lowstd/lowstd_curve.csv
    - label: "the same run trained on to 20 M (the shipped `sbx-ppo_vsslocking_v2_line`)"
      curve: baselines/agents/sbx-ppo_vsslocking_v2_line_curve.csv
    - label: "SBX SAC (`sac.yml`, 32 robots, 2 gradient steps per 32 transitions), stopped at 1 M"
      curve: baselines/runs/optimum/sac/sac_curve.csv

randomisation-study:
  metrics: [success, tracking_rms, tracking_max, energy_per_m]
  steps: [1000000, 2000000, 5000000, 10000000]
  rows:
    - label: "`RollbotVSSLocking-v2`, `randomize=True`, the optimum study's `log_std_init` −2 recipe"
      curve: baselines/runs/randomisation/rand_low/rand_low_curve.csv
    - label: "the same with the mass and base setpoints observed (`observe_setpoints=True`: the shipped `sbx-ppo_vsslocking_v2_rand_line`)"
      curve: baselines/runs/randomisation/rand_low_sp/rand_low_sp_curve.csv
    - label: "`RollbotNominal-v1`, `randomize=True`, setpoints observed (SBX PPO, `ppo.yml`'s nominal section, `log_std_init` −2)"
      curve: baselines/runs/randomisation/nom_rand_sp/nom_rand_sp_curve.csv

# Learning on slopes and rough ground (issue 38): SB3 PPO on RollbotVSSLockingTerrain-v0 (the
# recommended robot) and RollbotNominalTerrain-v0, randomised robots, the terrain curriculum, seed
# 1000, each evaluated every 250 k steps on 20 episodes of the terrain ID's own draws (its evaluation
# seeds 11000-11009); two runs side by side on the 2 cores, each from its own worktree snapshot.
# The runs' scripts and commits are in baselines/runs/terrain/README.md. From scratch and from the
# controller in two tables, as the issue asks.
terrain-scratch:
  page: docs/results/terrain.md
  metrics: [success, tracking_rms, tracking_max, energy_per_m]
  steps: [1000000, 2000000, 5000000, 10000000]
  rows:
    - label: "from scratch: the terrain recipe (`ppo_terrain.yml`)"
      curve: baselines/runs/terrain/plain_vss/ppo_vsslockingterrain_line_curve.csv
    - label: "from scratch: the same with the last 8 observations (`history=8`)"
      curve: baselines/runs/terrain/hist8_vss/ppo_vsslockingterrain_line_curve.csv

terrain-controller:
  page: docs/results/terrain.md
  metrics: [success, tracking_rms, tracking_max, energy_per_m]
  steps: [250000, 1000000, 2000000, 5000000]
  rows:
    - label: "from the controller: cloned (DAgger, `history=8`), then PPO with the flat recipe's holding cost, stopped"
      curve: baselines/runs/terrain/clone_vss_holdcost/clone_vss_holdcost_curve.csv
    - label: "from the controller: cloned (DAgger, `history=8`), then PPO on the env's reward, stopped"
      curve: baselines/runs/terrain/clone_vss/ppo_vsslockingterrain_line_curve.csv
    - label: "from the controller: PPO as a residual on the slope controller (`ppo_terrain_residual.yml`)"
      curve: baselines/runs/terrain/res_vss/ppo_residual_vsslockingterrain_line_curve.csv
      zero_action: {sidecar: baselines/runs/terrain/res_vss/ppo_residual_vsslockingterrain_line.yml, eval_seed: 11000}
    - label: "from the controller: the same residual on the nominal robot (`RollbotNominalTerrain-v0`)"
      curve: baselines/runs/terrain/res_nominal/ppo_residual_nominalterrain_line_curve.csv
      zero_action: {sidecar: baselines/runs/terrain/res_nominal/ppo_residual_nominalterrain_line.yml, eval_seed: 11000}
