# rrl_memory_tuned.yaml with networks a quarter of the size: hidden layers of 128 instead of 256
# for the actor and both critics, and batches of 256 instead of 384 (issue 27's sweep
# experiments/sweeps/cheaper-networks: 6 trials, each given the same 15 minutes on one thread).
# It ran the tuned preset's whole 1.3 M env steps in 7.0 minutes, where the tuned networks
# reached 0.64 M, and its validation objective was level with theirs (96.47 against 96.00, one
# seed each; the six trials spread over 95.73-96.73). On the three validation sets of 500
# episodes its three seeds score 96.47-96.93, the tuned preset's three fresh seeds 96.33-97.00;
# a run takes about a third of the time (experiments/sweeps/cheaper-networks/README.md).
# Outside the protocol.
#
#   socnav train configs/train/rrl_memory_small.yaml
#   socnav eval configs/eval/val.yaml --local sac:runs/rrl_memory_small/checkpoints/best.ckpt
extends: rrl_memory_tuned.yaml
learner:
  hidden: [128, 128]
  batch_size: 256
