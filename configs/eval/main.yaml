# The main job's evaluation (scripts/main.sh): the test scenes of the iGibson set when its maps
# are present, else of the generated floor plans; 3 and 6 pedestrians, both modes, 10 episodes
# each (240 episodes with iGibson's 6 test scenes), the same episodes for every planner.
#
#   socnav eval configs/eval/main.yaml --local dwa --out runs/main-dwa
eval:
  scene_set: auto
  split: test
  peds: [3, 6]
  modes: [coop, uncoop]
  episodes: 10
  seed: 123
  local: straight
  num_envs: 16
global:
  planner: none
