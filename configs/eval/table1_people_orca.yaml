# configs/eval/table1_people.yaml with ORCA moving the pedestrians: the same groups, talking
# groups and waiting pedestrians, ORCA's groups keeping formation (envs/groups.h). Outside the
# protocol.
#
#   socnav eval configs/eval/table1_people_orca.yaml --local dwa --global ppp
extends: table1_people.yaml
crowd:
  model: orca
