# configs/train/general_close.yaml trained on crowds that behave more like people (issue 30):
# each group of pedestrians moved by ORCA or by the social force model (crowd.model mix, half
# each, the pysocialforce preset), in groups of 1 + Poisson(1.1), half the groups standing to
# talk at each goal and a third of those alone waiting there (configs/eval/table1_people.yaml's
# crowd). Outside the protocol.
#
#   socnav train configs/train/general_people.yaml --out runs/general-people
#   socnav eval configs/eval/table1_people.yaml --local sac:runs/general-people/checkpoints/best.ckpt --global ppp
extends: general_close.yaml
crowd:
  model: mix
  group_lambda: 1.1
  talk_share: 0.5
  wait_share: 0.33
sfm:
  preset: pysocialforce
