# The validation protocol of training (the 2 val scenes, 3 cooperative pedestrians, deterministic
# policy) on 250 fresh episodes per scene: checkpoints are selected on the 250 episodes per
# scene of `validation:` (seed 1000), so their SR there is biased upwards by the selection;
# this set (seed 2000) confirms it. About 5 s per policy.
#
#   socnav eval configs/eval/val.yaml --local sac:runs/rrl/checkpoints/best.ckpt --out runs/val-rrl
#   socnav eval configs/eval/val.yaml --local straight --out runs/val-straight
eval:
  scene_set: auto
  split: val
  peds: [3]
  modes: [coop]
  episodes: 250
  seed: 2000
  local: straight
  num_envs: 16
global:
  planner: none
