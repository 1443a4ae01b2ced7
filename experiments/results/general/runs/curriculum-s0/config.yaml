# The resolved config of this run. Where it differs from the protocol's values (operational keys left out):
#   crowd.mode: mixed (protocol: coop)
#   crowd.peds_max: 10 (protocol: 5)
#   env.scenes: configs/scenes/general.yaml (protocol: proc)
#   global.map_knowledge: observed (protocol: full)
#   global.planner: ppp (protocol: none)
#   learner.actor_lr: 0.00066 (protocol: 0.0003)
#   learner.alpha_lr: 0.00066 (protocol: 0.0003)
#   learner.batch_size: 384 (protocol: 256)
#   learner.bc.weight: 1 (protocol: 0)
#   learner.critic_lr: 0.00066 (protocol: 0.0003)
#   replay.capacity: 1000000 (protocol: 1500000)
#   reward.ped_avoidance_radius_m: 0.6 (protocol: 1)
#   sensor.memory.steps: 50 (protocol: 0)
#   train.collect.demos: teachers (protocol: takeovers)
#   train.collect.mean_action_fraction: 0.25 (protocol: 0)
#   train.collect.straight_fraction: 0.5 (protocol: 0)
#   train.collect.takeover_penalty: -10 (protocol: 0)
#   train.collect.teacher.mode: yield (protocol: straight)
#   train.collect.teacher.stall_steps: 50 (protocol: 0)
#   train.curriculum.enabled: true (protocol: false)
#   train.updates_per_step: 0.05 (protocol: 0.02)
#   validation.interval_steps: 250000 (protocol: 200000)
#   validation.modes: [coop, uncoop] (protocol: [coop])
#   validation.peds: [3, 6, 9] (protocol: [3])
maps:
  dir: ""
  inflation_radius_m: 0.25
planner:
  connectivity: 8
  waypoint_spacing_m: 0.5
episode:
  min_path_m: 5
  max_path_m: 15
  max_steps: 500
  goal_radius_m: 0.3
  collision_radius_m: 0.3
  psv_radius_m: 0.5
  max_sample_tries: 10000
robot:
  max_speed_mps: 0.5
  max_turn_rps: 1.570796327
  dt_s: 0.1
  stuck_contacts: 5
env:
  scenes: configs/scenes/general.yaml
  split: train
  scene_schedule: random
  seed: 0
  threads: 1
crowd:
  peds_min: 1
  peds_max: 10
  mode: mixed
  model: orca
  goal_radius_m: 0.3
  stuck_steps: 20
  stuck_fraction: 0.1
  waypoint_spacing_m: 1
  spawn_robot_clearance_m: 1
  spawn_separation_m: 1
  robot_radius_m: 0.5
  path_inflation_m: 0.55
  wait_share: 0
  wait_min_s: 2
  wait_max_s: 8
  step_aside_after_s: 0
  step_aside_for_s: 1
  group_lambda: 0
  group_max: 4
  talk_share: 0
orca:
  neighbor_dist: 5
  max_neighbors: 10
  time_horizon: 2
  time_horizon_obst: 2
  radius: 0.5
  max_speed: 0.5
  pref_speed: 0.5
  dt: 0.1
  revert_into_walls: false
  wall_segments: true
sfm:
  preset: pysocialforce
  tau_s: 0.5
  lambda: 2
  gamma: 0.35
  n: 2
  n_prime: 3
  neighbor_dist_m: 5
sensor:
  fov_deg: 90
  range_m: 5
  map_cells: 100
  map_resolution_m: 0.1
  num_rays: 0
  goal_dist_scale_m: 15
  waypoint_dist_scale_m: 2.5
  ped_dist_scale_m: 5
  memory:
    steps: 50
    in_slots: false
reward:
  preset: rrl
  goal: 20
  ped_collision: -20
  wall_contact: -10
  waypoint_reached: 0.8
  waypoint_radius_m: 0.1
  waypoint_lookahead: 3
  waypoint_distance: 0.3
  orientation_mode: difference
  orientation: 0.3
  ped_avoidance: 1
  ped_avoidance_radius_m: 0.6
  ped_avoidance_from: visible
  timestep: -0.001
  ped_ttc: 0
  ped_ttc_horizon_s: 2
global:
  planner: ppp
  latency_steps: 2
  threads: 1
  queue_capacity: 256
  fallback_backoff_steps: 5
  map_knowledge: observed
  unknown_cost: 0.25
  observed_prior: none
  prior_block_m: 0.5
  prior_cost: 20
  lethal_radius_m: 0.4
  trigger_distance_m: 0.5
  trigger_waypoints: 5
  length_slack: 0.03
  start_escape_radius_m: 1
  ppp:
    sigma_along_m: 1
    sigma_lateral_m: 0.7
    shift_m: 0.2
    weight_near_m: 1
    weight_far_m: 2.5
    weight_far: 0.5
    standing_speed_mps: 0.05
    standing_sigma_m: 0.7
    cost_scale: 14
    cost_threshold: 0.5
    window_sigmas: 3
learner:
  encoder: rays
  device: cpu
  torch_threads: 1
  seed: 0
  gamma: 0.99
  tau: 0.005
  batch_size: 384
  hidden: [256, 256]
  feature_dim: 256
  actor_lr: 0.00066
  critic_lr: 0.00066
  alpha_lr: 0.00066
  init_alpha: 1
  auto_entropy: true
  target_entropy: -2
  log_std_min: -20
  log_std_max: 2
  freeze_encoder: false
  bc:
    weight: 1
    decay_updates: 0
  rays:
    count: 45
replay:
  capacity: 1000000
  sampling: uniform
  priority_collision: 4
  priority_near_ped: 3.5
  priority_other: 2.5
  final_capacity: 0
  seed: 0
train:
  name: general_curriculum
  num_envs: 32
  updates_per_step: 0.05
  warmup_steps: 10000
  collect:
    epsilon_random: 0
    mean_action_fraction: 0.25
    straight_fraction: 0.5
    teacher:
      stall_steps: 50
      mode: yield
      yield_radius_m: 1.3
      yield_back_m: 0.8
      yield_clear_m: 1.5
      yield_max_steps: 40
      yield_aside_clear_m: 1.1
    takeover_penalty: -10
    demos: teachers
  log_interval: 20000
  policy_sync_updates: 20
  budget_steps: 1000000
  budget_minutes: 0
  seed: 0
  threads: 1
  synchronous: false
  curriculum:
    enabled: true
    start_peds: 1
    up: 0.1
    down: 0.3
checkpoint:
  interval_steps: 250000
  keep_last: 3
  replay: false
validation:
  interval_steps: 250000
  episodes: 10
  peds: [3, 6, 9]
  modes: [coop, uncoop]
  seed: 1000
  num_envs: 16
  baselines: [straight]
dwa:
  v_samples: 21
  omega_samples: 37
  horizon_s: 1
  dt_s: 0.1
  max_speed_mps: 0
  max_turn_rps: 0
  reverse: true
  heading_weight: 0.4
  speed_weight: 1
  obstacle_weight: 0.1
  clearance_m: 0.2
  obstacle_range_m: 5
  obstacle_cost: inverse
  peds_as_obstacles: true
  unknown_is_obstacle: false
  target_lookahead_m: 0.5
  target_search_waypoints: 10
  no_admissible: escape
  stuck_turn: true
dist:
  timeout_s: 60
  save_all_ranks: false
