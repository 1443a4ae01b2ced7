# The sweep tests' base (tests/sweep/): the quick preset made tiny (the vector encoder, small
# networks, short episodes on 1-2 m paths, behaviour cloning of `straight` so that a few
# thousand env steps already separate a working learning rate from 0), a validation every
# 1000 env steps on 4 episodes per val scene.
sweep:
  name: tiny
  base: configs/train/quick.yaml
  overrides:
    env.scenes: proc
    learner.encoder: vector
    learner.hidden: [64, 64]
    learner.batch_size: 64
    replay.capacity: 20000
    train.num_envs: 8
    train.warmup_steps: 500
    train.log_interval: 1000
    train.collect.straight_fraction: 0.5
    train.collect.demos: teachers
    learner.bc.weight: 1
    checkpoint.interval_steps: 1000
    validation.interval_steps: 1000
    validation.episodes: 4
    validation.num_envs: 4
    validation.baselines: []
    episode.max_steps: 60
    episode.min_path_m: 1
    episode.max_path_m: 2
  space:
    learner.actor_lr: {type: categorical, choices: [0.003, 0.001]}
    train.updates_per_step: {type: categorical, choices: [0.25, 0.5]}
  sampler: grid
  trials: 4
  trial_budget: {steps: 2000}
  objective: {metric: validation_sr, reduce: best, direction: maximize}
