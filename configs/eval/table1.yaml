# The paper's evaluation protocol (protocol.md, "Training and evaluation"; Table I):
# the 6 test scenes of configs/scenes/igibson.yaml, 50 episodes per scene for each pedestrian
# count 3..10, each in cooperative and uncooperative mode (4800 episodes), 500 steps at most.
# Every planner gets the same episode keys, so all face identical episodes.
#
#   socnav eval configs/eval/table1.yaml --local dwa --global ppp --out runs/table1-dwa-ppp
#
# Learned local planners (sac:<checkpoint>) act deterministically (tanh of the mean) in eval.
eval:
  scene_set: igibson
  split: test
  peds: [3, 4, 5, 6, 7, 8, 9, 10]
  modes: [coop, uncoop]
  episodes: 50
  seed: 123
  local: dwa
  num_envs: 16
global:
  planner: none
  latency_steps: 2
episode:
  max_steps: 500
