# Issue 17's real sweep: the rrl_memory preset (the best one here, README "Results") over its
# learning rates, the update ratio and the batch size; 16 trials of at most 2.5 M env steps or
# 30 minutes each, TPE after 6 random trials, the median pruner from 1 M steps on. In the
# background, resumable after any interruption (the same command again):
#
#   nohup build/apps/socnav/socnav sweep experiments/sweeps/rrl-memory-lr-ratio.yaml \
#     --out runs/sweeps/rrl-memory-lr-ratio > runs/sweeps/rrl-memory-lr-ratio.log 2>&1 &
#   build/apps/socnav/socnav sweep experiments/sweeps/rrl-memory-lr-ratio.yaml \
#     --out runs/sweeps/rrl-memory-lr-ratio --status
#
# About 3.5 hours on this 2-core machine (2 trials at a time; 3 h 20 min measured), so it spans
# sessions whose runs/ does not survive: at a session's end snapshot the study and commit it,
#   bash experiments/sweeps/carry.sh save runs/sweeps/rrl-memory-lr-ratio \
#     experiments/sweeps/rrl-memory-lr-ratio
# and at the next one's start `carry.sh restore` with the same two folders before the command
# above (finished trials are kept, the ones that were running start again). At the end copy
# summary.md, the two PNGs and best.yaml to experiments/sweeps/rrl-memory-lr-ratio/, and compare
# the best trial's checkpoint (or, where it ran in an earlier session, a run of best.yaml) with
# the preset's on the three validation sets (configs/eval/val.yaml, seeds 1000, 2000, 3000, 500
# episodes each) with the sign test: experiments/analysis/compare_policies.sh sac:A sac:B --out DIR.
sweep:
  name: rrl-memory-lr-ratio
  base: configs/train/rrl_memory.yaml
  overrides:
    env.scenes: igibson
    validation.interval_steps: 250000   # 500 episodes a validation (~3 s), 10 per trial
  space:
    learner.actor_lr:                   # one rate for the actor, the critics and alpha
      type: float
      low: 3.0e-5
      high: 1.0e-3
      log: true
      also: [learner.critic_lr, learner.alpha_lr]
    train.updates_per_step: {type: categorical, choices: [0.01, 0.02, 0.05]}
    learner.batch_size: {type: int, low: 128, high: 512, step: 128}
  enqueue:                              # the preset itself first, as the reference trial
    - {learner.actor_lr: 1.0e-4, train.updates_per_step: 0.02, learner.batch_size: 256}
  sampler: {type: tpe, startup_trials: 6}
  trials: 16
  seeds: 1
  trial_budget: {steps: 2500000, minutes: 30}
  # The mean of the last 3 validations, not the best one: a best-of-10 pick reads high
  # (README: at 100 episodes a best-of-20 read 99 % where 500 fresh episodes gave 94).
  objective: {metric: validation_sr, reduce: mean_last_k, k: 3, direction: maximize}
  pruner: {type: median, warmup_steps: 1000000, startup_trials: 4}
