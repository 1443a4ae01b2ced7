# Planners that generalise (issue 28): rrl_memory_tuned.yaml's learner on a training
# distribution like the test's, not the paper's 7 houses with 1-5 cooperative pedestrians.
#   - layouts: configs/scenes/general.yaml, the 7 iGibson training houses and 400 generated
#     layouts (offices, corridor trees, caves, warehouses);
#   - crowds: 1-10 pedestrians per episode, cooperative or not (half each), as Table I's test
#     has 3-10 of both kinds;
#   - waypoints from PPP replanning during collection, as the policy is evaluated with PPP;
#   - the checkpoint kept is the one best on validation over both modes and 3, 6 and 9
#     pedestrians, on the val layouts of general.yaml (disjoint from every test layout).
# Outside the protocol: a preset of ours beside the paper's.
#
#   socnav train configs/train/general.yaml --out runs/general
#   socnav eval configs/eval/table1.yaml --local sac:runs/general/checkpoints/best.ckpt --global ppp
#   socnav eval configs/eval/unseen.yaml --local sac:runs/general/checkpoints/best.ckpt --global ppp
extends: rrl_memory_tuned.yaml
env:
  scenes: configs/scenes/general.yaml
crowd:
  peds_min: 1
  peds_max: 10
  mode: mixed
global:
  planner: ppp
  threads: 1
train:
  budget_steps: 1500000
checkpoint:
  interval_steps: 250000
validation:
  interval_steps: 250000
  episodes: 10           # per val scene, count and mode: 10 scenes x 3 x 2 x 10 = 600 episodes
  peds: [3, 6, 9]
  modes: [coop, uncoop]
