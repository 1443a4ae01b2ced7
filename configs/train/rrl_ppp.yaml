# RRL with the proactive pedestrian planner (PPP) replanning during training.
#   socnav train configs/train/rrl_ppp.yaml --budget-minutes 120
extends: rrl.yaml
global:
  planner: ppp
  threads: 1
