# RRL with A* replanning during training (visible pedestrians as static discs).
#   socnav train configs/train/rrl_astar.yaml --budget-minutes 120
extends: rrl.yaml
global:
  planner: astar
  threads: 1
