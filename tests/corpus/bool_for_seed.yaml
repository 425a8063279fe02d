# corpus: true as a seed
seed: true
sim:
  time_step: 0.001
  gravity: 9.81
scene:
  bench:
    center_xy:
    - 1.03
    - 0.0
    size_xy:
    - 0.7
    - 1.6
    height: 0.75
  station:
    front_xy:
    - 0.78
    - 0.33
    yaw: 0.0
    width: 0.6
    depth: 0.45
    height: 0.6
    opening_height: 0.34
    sash:
      mass: 3.6
      travel: 0.3
      friction: 6.0
      counterbalance_deficit: 2.0
      damping: 4.0
  vessel:
    xy:
    - 0.9
    - 0.15
    glass_mass: 0.12
    fill_mass: 0.24
  holder:
    xy:
    - 0.82
    - -0.42
    clearance: 0.003
  obstacles:
    ecms:
      xyz:
      - 1.08
      - -0.45
      - 0.95
      size:
      - 0.3
      - 0.32
      - 0.4
  robot:
    base_xy:
    - 0.0
    - 0.0
    base_yaw: 0.0
    home:
    - -0.406
    - -2.209
    - 1.551
    - 0.658
    - 1.165
    - 0.0
  gripper:
    grip_force: 40.0
    speed: 0.05
controller:
  name: mbsmc
  gains:
    P1: 100.0
    P2: 1.0
    P3: 60.0
plant:
  model_payload_mass: 0.0
  link_mass_scale: 1.05
  encoder_noise: 1.0e-05
  delay_cycles: 1
safety:
  spill_tilt_deg: 20.0
  vessel_tilt_deg: 10.0
  glass_force: 40.0
  tracking_error: 0.05
steps:
- open_window
- grasp_vessel
- place_in_holder
- return_vessel
- close_window
failure_policy: abort
