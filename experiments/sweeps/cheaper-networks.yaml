# Issue 27's last item: are smaller networks as good per wall-clock minute? The tuned preset
# (configs/train/rrl_memory_tuned.yaml) on a grid of critic/actor hidden sizes and batch sizes,
# every trial given the same 15 minutes (one thread each, two trials at a time on the 2-core
# machine), so a cheaper network's extra env steps and updates count for it. Objective: the mean
# of the last 3 validations (500 episodes each, every 100 k env steps).
#
#   socnav sweep experiments/sweeps/cheaper-networks.yaml --out runs/sweeps/cheaper-networks
#   socnav sweep experiments/sweeps/cheaper-networks.yaml --out runs/sweeps/cheaper-networks --status
#
# About 50 minutes (6 trials, 2 at a time). Results: experiments/sweeps/cheaper-networks/.
sweep:
  name: cheaper-networks
  base: configs/train/rrl_memory_tuned.yaml
  overrides:
    env.scenes: igibson
    validation.interval_steps: 100000
  space:
    learner.hidden: {type: categorical, choices: [[256, 256], [192, 192], [128, 128]]}
    learner.batch_size: {type: categorical, choices: [384, 256]}
  sampler: {type: grid}
  trials: 6
  seeds: 1
  trial_budget: {steps: 1300000, minutes: 15}
  objective: {metric: validation_sr, reduce: mean_last_k, k: 3, direction: maximize}
