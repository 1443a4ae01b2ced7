# A first run in about a minute: generated floor plans (no map files needed), 2 of the proc
# test scenes, 3 and 6 pedestrians, both modes, 5 episodes each (40 episodes).
#
#   socnav eval configs/eval/quick.yaml --local straight --out runs/quick
eval:
  scene_set: proc
  split: test
  scenes: ["proc:301:20", "proc:303:18"]
  peds: [3, 6]
  modes: [coop, uncoop]
  episodes: 5
  seed: 123
  local: straight
  num_envs: 8
global:
  planner: none
episode:
  max_steps: 500
