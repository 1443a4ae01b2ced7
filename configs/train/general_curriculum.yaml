# general_close.yaml with the crowd curriculum on (learner/curriculum.h, NavRep's rule): training
# starts with at most 1 pedestrian, and each successful episode raises the crowd's maximum by 0.1,
# each failed one lowers it by 0.3, within crowd.peds_min..peds_max (1..10). The level settles
# where three episodes in four succeed. Validation and checkpoint choice are general_close's
# (both modes, 3/6/9 pedestrians). Outside the protocol.
#
#   socnav train configs/train/general_curriculum.yaml --out runs/general-curriculum
extends: general_close.yaml
train:
  curriculum:
    enabled: true
    start_peds: 1
