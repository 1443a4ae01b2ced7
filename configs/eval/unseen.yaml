# Held-out evaluation (issue 28): configs/scenes/unseen.yaml's layouts with Table I's crowds
# (3-10 pedestrians, cooperative and not), 10 episodes a cell: 11 scenes x 8 counts x 2 modes x
# 10 = 1,760 episodes. Run it from the repository root (the Willow map's path is relative).
#
#   socnav eval configs/eval/unseen.yaml --local sac:<policy> --global ppp
#   socnav eval configs/eval/unseen.yaml --local dwa --global ppp
eval:
  scene_set: configs/scenes/unseen.yaml
  split: test
  peds: [3, 4, 5, 6, 7, 8, 9, 10]
  modes: [coop, uncoop]
  episodes: 10
  seed: 4321
  local: dwa
  num_envs: 16
global:
  planner: none
  latency_steps: 2
episode:
  max_steps: 500
