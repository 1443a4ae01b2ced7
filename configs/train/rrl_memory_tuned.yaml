# rrl_memory.yaml with the best values of the sweep experiments/sweeps/rrl-memory-lr-ratio
# (trial 12 of 16, its README): one rate of 6.6e-4 for the actor, the critics and alpha (the
# preset's is 1e-4), 0.05 updates per env step (0.02) and batches of 384 (256). It learns in
# half the env steps: the best trials all have a rate of 6e-4 to 1e-3 with this ratio. On the
# three validation sets: 98.27 % for trial 12, 96.33-97.00 % for three fresh seeds, against
# 93.87-96.00 % for five runs of rrl_memory.yaml's values at 2.5-3 M env steps. The budget is
# in env steps, what the trials reached in their 30 minutes, so a run is the same length on any
# machine; at 2.5x the updates per env step the learner bounds it (29 minutes on 2 cores here).
#
#   socnav train configs/train/rrl_memory_tuned.yaml
#   socnav eval configs/eval/val.yaml --local sac:runs/rrl_memory_tuned/checkpoints/best.ckpt
extends: rrl_memory.yaml
learner:
  actor_lr: 6.6e-4
  critic_lr: 6.6e-4
  alpha_lr: 6.6e-4
  batch_size: 384
train:
  updates_per_step: 0.05
  budget_steps: 1300000
  budget_minutes: 0
validation:
  interval_steps: 250000
