# general.yaml with a time-to-collision penalty (issue 28's avoidance-shape experiment): the
# general preset's policies fail on Table I mostly by colliding with uncooperative pedestrians
# they saw coming (every collision of general-s0+PPP in 540 uncooperative episodes was with a
# pedestrian seen in the last 2 s, 96 of 162 within 45 degrees of the heading), where the
# protocol's avoidance term acts only within 1 m. This adds -ped_ttc (1 - ttc / horizon) while
# the least time to collision with a visible pedestrian is under the horizon
# (envs/rewards.h). Outside the protocol.
#
#   socnav train configs/train/general_ttc.yaml --out runs/general-ttc
extends: general.yaml
reward:
  ped_ttc: 1.0
  ped_ttc_horizon_s: 2.0
train:
  budget_steps: 1000000
