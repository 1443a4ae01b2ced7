# The paper's RL baseline: the same SAC and schedule with the baseline reward (the RRL reward
# without its orientation and pedestrian-avoidance terms) and no global replanning.
#   socnav train configs/train/rl_baseline.yaml --budget-minutes 120
extends: rrl.yaml
reward:
  preset: rl_baseline
