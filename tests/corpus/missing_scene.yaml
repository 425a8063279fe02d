# corpus: no scene
seed: 7
sim:
  time_step: 0.001
  gravity: 9.81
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
