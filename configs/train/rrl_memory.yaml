# The RRL preset with what lifted it above the `straight` waypoint follower here (README,
# "Showing the learner its own stalls"): a 50-step memory of the pedestrians that left the 90
# degree view, appended after the protocol's 26 observation floats (which stay as they are);
# collection slots that act with the policy's mean or follow `straight`; a `yield` teacher for
# stalls, with a penalty on its takeover; Q-filtered cloning of the teachers' steps; learning
# rates of 1e-4. The `rrl-bc-memx` runs, 60 minutes each, three seeds: means of 96.3, 96.1 and
# 96.2 % on the three validation sets from 2.5, 3 and 3.5 M env steps on, against `straight`'s
# 94.7 %.
#
#   socnav train configs/train/rrl_memory.yaml --budget-minutes 60
#   socnav eval configs/eval/val.yaml --local sac:runs/rrl_memory/checkpoints/best.ckpt
# (the checkpoint carries sensor.memory; evaluation applies it)
extends: rrl.yaml
sensor:
  memory:
    steps: 50
learner:
  actor_lr: 1.0e-4
  critic_lr: 1.0e-4
  alpha_lr: 1.0e-4
  bc:
    weight: 1.0
train:
  budget_minutes: 60
  collect:
    mean_action_fraction: 0.25
    straight_fraction: 0.5
    teacher:
      stall_steps: 50
      mode: yield
    takeover_penalty: -10
    demos: teachers
