# Table I's test split (configs/eval/table1.yaml) with pedestrians that behave more like people
# (issue 30): moved by the social force model (pysocialforce preset), walking in groups of
# 1 + Poisson(1.1) (pedsim_simulator's law) of at most 4, half the groups standing to talk at
# each goal and a third of those alone waiting there, 2-8 s each time. Same starts, goals and
# counts as Table I; the crowd differs. Outside the protocol.
#
#   socnav eval configs/eval/table1_people.yaml --local dwa --global ppp
extends: table1_sfm.yaml
crowd:
  group_lambda: 1.1
  talk_share: 0.5
  wait_share: 0.33
