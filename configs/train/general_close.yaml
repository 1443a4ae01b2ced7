# general_observed.yaml with the pedestrian-avoidance penalty acting within 0.6 m of a visible
# pedestrian instead of the protocol's 1.0 m (issue 28, the standoff): the 1.0 m term made the
# policy hang back from pedestrians it could pass, and its episodes ended in time-outs (9 % of
# Table I's with the 1.0 m term). The replay's "near a pedestrian" follows the same radius.
# Outside the protocol.
#
#   socnav train configs/train/general_close.yaml --out runs/general-close
#   socnav eval configs/eval/table1.yaml --local sac:runs/general-close/checkpoints/best.ckpt --global ppp
#   socnav eval configs/eval/unseen.yaml --local sac:runs/general-close/checkpoints/best.ckpt --global ppp
extends: general_observed.yaml
reward:
  ped_avoidance_radius_m: 0.6
