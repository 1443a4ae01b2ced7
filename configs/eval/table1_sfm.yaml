# Table I's test split (configs/eval/table1.yaml: 6 houses x 3..10 pedestrians x CoOp/UnCoOp x
# 50) with pedestrians moved by the social force model (envs/sfm.h) instead of ORCA: the
# robustness table of issue 30 (experiments/crowds/). Same episodes (starts, goals, crowd
# spawns and paths); only how the pedestrians move differs. Outside the protocol.
#
#   socnav eval configs/eval/table1_sfm.yaml --local dwa --global ppp
extends: table1.yaml
crowd:
  model: sfm
sfm:
  preset: pysocialforce
