# The general preset against mixed crowds (issue 30): each pedestrian is moved by ORCA or by the
# social force model (crowd.model mix, sfm.preset pedsim), half each, so the policy meets
# pedestrians that do not reciprocate ORCA's avoidance. Outside the protocol.
#
#   socnav train configs/train/general_mix.yaml --out runs/general-mix
#   socnav eval configs/eval/table1_sfm.yaml --local sac:runs/general-mix/checkpoints/best.ckpt --global ppp
extends: general.yaml
crowd:
  model: mix
train:
  budget_steps: 1000000
