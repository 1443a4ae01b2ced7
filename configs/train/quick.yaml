# A first training run in a few minutes on generated floor plans (no map files needed):
# 2,000 random warm-up steps, 60,000 env steps, a checkpoint and a validation every 20,000.
#
#   socnav train configs/train/quick.yaml                  # -> runs/quick/
#   socnav eval configs/eval/quick.yaml --local sac:runs/quick/checkpoints/best.ckpt
extends: rrl.yaml
replay:
  capacity: 100000
train:
  num_envs: 16
  updates_per_step: 0.02
  warmup_steps: 2000
  log_interval: 5000
  budget_steps: 60000
  budget_minutes: 10
checkpoint:
  interval_steps: 20000
  keep_last: 2
validation:
  interval_steps: 20000
  episodes: 5
