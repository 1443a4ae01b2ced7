# A first training run in ten minutes (the main job, scripts/main.sh): the RRL preset on the
# iGibson train scenes when their maps are present, else on generated floor plans; the learner
# at its full rate (about 50 updates/s, 30k updates), a validation every 250k env steps.
#
#   socnav train configs/train/quick.yaml                  # -> runs/quick/
#   socnav eval configs/eval/main.yaml --local sac:runs/quick/checkpoints/best.ckpt
extends: rrl.yaml
replay:
  capacity: 300000       # ~1.1 GiB
train:
  warmup_steps: 10000
  log_interval: 50000
  budget_steps: 0
  budget_minutes: 10
checkpoint:
  interval_steps: 250000
  keep_last: 2
validation:
  interval_steps: 250000
  episodes: 10
