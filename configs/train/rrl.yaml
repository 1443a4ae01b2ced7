# The paper's RRL: SAC local planner trained with the episode's first waypoints as the only
# global guidance (global.planner none), the RRL reward, 1-5 cooperative pedestrians per episode
# on the train split. train.threads is the one thread budget (0: every core): collection and the
# learner get half each, so on two cores one thread each.
#
#   socnav train configs/train/rrl.yaml --budget-minutes 120        # -> runs/rrl/
#   socnav train configs/train/rrl.yaml --budget-minutes 120 --resume
#   socnav eval configs/eval/table1.yaml --local sac:runs/rrl/checkpoints/best.ckpt
env:
  scenes: auto           # the iGibson maps when present, else generated floor plans
  seed: 0
crowd:
  peds_min: 1
  peds_max: 5
  mode: coop
reward:
  preset: rrl
episode:
  max_steps: 500
learner:
  encoder: rays
  device: cpu
  batch_size: 256
  gamma: 0.99
  tau: 0.005
# Not the protocol's 1.5 M prioritised replay (replay.capacity=1500000 replay.sampling=reward_type,
# ~5.9 GB): Table I's committed runs were trained with this one, and prioritised sampling showed
# no gain here (experiments/rrl/README.md: 94 % against 93 % best validation).
replay:
  capacity: 1000000      # ~3.9 GB
  sampling: uniform
train:
  threads: 0
  num_envs: 32
  updates_per_step: 0.02   # ~40 updates/s beside ~2,000 env steps/s on this machine
  warmup_steps: 10000
  collect:
    epsilon_random: 0.0
  log_interval: 20000
  policy_sync_updates: 20
  budget_steps: 0
  budget_minutes: 120
checkpoint:
  interval_steps: 200000
  keep_last: 3
  replay: false
validation:
  interval_steps: 500000
  episodes: 250          # per val scene: 500 episodes, SR to +-2 points, ~3 s a validation
                         # (at 100, a best-of-20 pick read 99 % where 500 fresh ones gave 94)
  peds: [3]
  modes: [coop]
  seed: 1000
  num_envs: 16
global:
  planner: none
