# The general preset in buildings it has not mapped (issue 31): the global planner (PPP) plans
# on what the robot's rays have shown it this episode (global.map_knowledge observed), in
# collection and in validation, so the policy learns on the waypoints it will be given when
# the layout is unknown: optimistic through unseen space, replanned when a wall appears.
# Outside the protocol.
#
#   socnav train configs/train/general_observed.yaml --out runs/general-observed
#   socnav eval configs/eval/table1.yaml --local sac:runs/general-observed/checkpoints/best.ckpt \
#     --global ppp global.map_knowledge=observed
extends: general.yaml
global:
  map_knowledge: observed
train:
  budget_steps: 1000000
