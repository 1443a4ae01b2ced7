# The measurement behind `socnav sweep`'s default worker count (apps/sweep/README.md, "Workers
# and threads"): four short trials of the RRL preset on this machine's 2 cores, run as 2 workers
# of 1 thread each (the synchronous mode) and as 1 worker of 2 threads:
#   socnav sweep experiments/sweeps/workers.yaml --workers 2 --threads 2 --out /tmp/workers-2x1
#   socnav sweep experiments/sweeps/workers.yaml --workers 1 --threads 2 --out /tmp/workers-1x2
# then trials per hour = 4 / (the sweep's wall time in hours).
sweep:
  name: workers
  base: configs/train/rrl.yaml
  overrides:
    replay.capacity: 100000
    checkpoint.interval_steps: 20000
    validation.interval_steps: 20000
    validation.episodes: 10
  space:
    learner.actor_lr: {type: categorical, choices: [3.0e-4, 1.0e-4]}
    train.updates_per_step: {type: categorical, choices: [0.02, 0.05]}
  sampler: grid
  trials: 4
  trial_budget: {steps: 40000}
  objective: {metric: validation_sr, reduce: best, direction: maximize}
