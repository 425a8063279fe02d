# The paper's real job, a transfer across the lab: the vessel of electrolyte is taken out of the
# mixing station, driven 3.5 m to the ECMS machine on its own bench, set into the holder there for
# the measurement, taken back, driven home and returned; then the sash is closed. The Ridgeback
# drives between two docks (`scene.docks`), with its arm in the transport pose and the vessel in
# hand; its odometry errs by 1–2 % (drawn per episode), so every drive ends with a docking error
# the robot does not know until it looks at the fixture's tags.
#
# The sash stays open while the vessel travels: closing it takes the gripper, which holds the vessel.
#
# One run (the nominal cell): python run_task.py --task tasks/ecms_transfer.yaml
# A campaign: python run_task.py --task tasks/ecms_transfer.yaml --episodes 100 --report DIR
seed: 2026                  # the campaign seed: episode i's scene and seed come from (2026, i)

sim:
  time_step: 0.001          # 1 kHz physics and control
  gravity: 9.81

scene:
  bench:                    # lab bench in front of the Ridgeback
    center_xy: [1.03, 0.00]
    size_xy: [0.70, 1.60]
    height: 0.75
  station:                  # electrolyte mixing system: enclosure with a sliding glass sash
    front_xy: [0.78, 0.33]
    yaw: 0.0
    width: 0.60
    depth: 0.45
    height: 0.60
    opening_height: 0.34
    sash:
      mass: 3.6
      travel: 0.30
      friction: 6.0                 # N, guides' friction/stiction
      counterbalance_deficit: 2.0   # N, net weight left by the counterweight
      damping: 4.0                  # N·s/m
  vessel:                   # 250 mL beaker, 200 mL electrolyte
    xy: [0.90, 0.15]
    glass_mass: 0.12
    fill_mass: 0.24
  benches:
    ecms:                   # the ECMS machine's bench, 3.5 m along the lab from the mixing station's
      center_xy: [1.03, -3.50]
      size_xy: [0.70, 1.20]
      height: 0.75
  holder:                   # socket by the ECMS machine, on its bench
    xy: [0.82, -3.92]
    bench: ecms
    clearance: 0.003
  obstacles:
    ecms:                   # electrochemical measurement station (static)
      xyz: [1.08, -3.95, 0.95]
      size: [0.30, 0.32, 0.40]
  docks:
    ecms:                   # in front of the ECMS bench, as `start` is in front of the mixing station's
      xy: [0.0, -3.50]
      yaw: 0.0
  robot:
    base_xy: [0.0, 0.0]
    base_yaw: 0.0
    home: [-0.406, -2.209, 1.551, 0.658, 1.165, 0.0]   # TCP at (0.645, 0.10, 0.95) m, pointing into the station
  gripper:
    grip_force: 40.0        # N, Hand-E range 20-185 N; gentle for glass
    speed: 0.05

controller:
  name: mbsmc               # --controller overrides; gains default to the paper's PSO result
  gains: {P1: 100.0, P2: 1.0, P3: 60.0}

plant:                      # how the simulated robot differs from the controller's model
  model_payload_mass: 0.0   # the model does not know the vessel it carries (0.36 kg)
  link_mass_scale: 1.05     # links 5 % heavier than the URDF
  encoder_noise: 1.0e-5     # rad
  delay_cycles: 1           # command reaches the joints one 1 ms cycle late

placement:                  # how the held vessel is set down (executive/execution/placement.py)
  strategy: search          # the paper's `position` lowers to 0.5 mm above where the robot believes the
                            # socket floor is; the camera's look at the vessel in the fingers is good to
                            # 0.5 mm (1 σ), so about one set-down in six meets the floor while the line still
                            # moves, and some strike it (42.7 and 49.6 N on the glass in 2 of 100 scenes). A lab
                            # sets glass down as a force task: slow near the support, stopped by the wrist
                            # F/T sensor when the support takes the vessel's weight, never pushed through a rim.
                            # The holder is seen after a 3.5 m drive, level, with the vessel in hand: range is
                            # that look's weak direction, and 1.6 mm of it met the rim of a 2.4 mm clearance.
                            # On a rim, `search` lifts 1 mm and spirals onto the socket

safety:
  vessel_tilt_deg: 10.0
  glass_force: 40.0         # N on the glass from anything but the fingers
  tracking_error: 0.05      # rad

steps:
  - open_window
  - pick: {from: station}
  - drive: {to: ecms}
  - place: {into: holder}
  - pick: {from: holder}
  - drive: {to: start}
  - place: {into: station}
  - close_window

failure_policy: abort

variation:
  # What a campaign draws is the world's: the robot is told the map (the scene above) and finds the
  # rest with its own sensors (perception.localise: the station's and the holder's AprilTags, the
  # vessel in a depth image). `known: true` puts a draw in the map as well (the lab measured it for
  # the robot). Each episode's task.yaml keeps the split: the map as written, the draws under `actual:`.
  # --- where things stand ------------------------------------------------------------------
  scene.robot.base_xy:
    normal: {std: 0.010, truncate: [-0.025, 0.025]}
    offset: true
    why: "the first dock: the Ridgeback docks by its LiDAR map alone, without fine positioning: about a centimetre and a
      degree per axis (1 σ). Clearpath publishes no docking figure for it; map-based docking is
      centimetre-level (NISTIR 8140, 2016), and fiducials or touch bring a lab robot to ±1.2 mm / ±0.4°
      (Scamarcio et al., 2025). Beyond 2.5 σ its docking check fails and it docks again"
  scene.robot.base_yaw:
    normal: {std: 0.01745, truncate: [-0.04363, 0.04363]}
    offset: true
    why: "the same dock's heading: 1° (1 σ), redocked beyond 2.5°"
  scene.vessel.xy:
    normal: {std: 0.003, truncate: [-0.008, 0.008]}
    offset: true
    why: "put down by hand on the outline printed on the station floor: 3 mm (1 σ) per axis; a beaker
      more than 8 mm off the outline is visibly wrong and is put back"
  scene.holder.xy:
    uniform: [-0.003, 0.003]
    offset: true
    why: "screwed to the bench through slotted holes; refitted after cleaning, it sits within ±3 mm"
  scene.station.front_xy:
    normal: {std: 0.002, truncate: [-0.005, 0.005]}
    offset: true
    why: "the mixing station stands on the bench unfixed and is nudged when the bench is wiped: 2 mm (1 σ)"
  scene.station.yaw:
    uniform: [-0.010, 0.010]
    offset: true
    why: "… and squared to the bench edge by eye, ±0.57°"
  # --- the vessel and its fill --------------------------------------------------------------
  scene.vessel.fill_mass:
    uniform: [0.18, 0.30]
    group: fill
    known: true
    why: "150–250 mL of electrolyte at 1.2 g/mL, as the synthesis step leaves it; the dispenser reports the
      volume, so the robot knows it"
  scene.vessel.fill_height:
    uniform: [0.0433, 0.0722]
    group: fill
    known: true
    why: "the same fill as a column in the 66.4 mm bore (150 mL → 43 mm, 250 mL → 72 mm): drawn in
      one group with the mass, so mass and height always belong to one fill"
  scene.vessel.friction:
    uniform: [0.5, 1.0]
    why: "the pads on dry borosilicate ≈ 0.9–1.0; a film of electrolyte run down the outside brings
      it to ≈ 0.5"
  scene.holder.clearance:
    uniform: [0.002, 0.004]
    why: "3D-printed sockets: 3 mm ± 1 mm radial clearance from shrinkage and the beaker's own
      ±0.5 mm diameter tolerance"
  # --- the sash -----------------------------------------------------------------------------
  scene.station.sash.friction:
    uniform: [4.0, 10.0]
    why: "the guides' friction, clean to fouled with dried electrolyte: 4–10 N measured on bench
      enclosures of this size"
  scene.station.sash.counterbalance_deficit:
    uniform: [0.5, 3.5]
    why: "the counterweight's cord and pulleys age: 0.5–3.5 N left unbalanced (always below the
      friction, so the sash stays where it is left)"
  # --- the arm ------------------------------------------------------------------------------
  plant.link_mass_scale:
    uniform: [1.0, 1.10]
    why: "CAD-vs-real link masses: the nominal +5 % ± 5 %"
  plant.viscous:
    uniform: [0.7, 1.5]
    scale: true
    why: "joint friction with temperature and grease: −30 % (warm) to +50 % (cold start), per joint"
  plant.coulomb:
    uniform: [0.7, 1.5]
    scale: true
    why: "as the viscous part, per joint"
  plant.encoder_noise:
    uniform: [0.5e-5, 2.0e-5]
    why: "a 19-bit absolute encoder is 1e-5 rad; a factor 2 either way with cabling and EMI"
  plant.delay_cycles:
    choice: {values: [1, 2], weights: [3, 1]}
    why: "two command paths exist in the lab's cells: the arm's 1 kHz real-time link (1 cycle) and a
      500 Hz interface that adds one (UR RTDE at 500 Hz is 2 ms); a quarter of the sessions use it"
  plant.odometry_scale_error:
    uniform: [-0.02, 0.02]
    why: "mecanum rollers slip with the floor and the load: the wheel odometry's travel is 1–2 % off, the
      same way through a session (a 3.5 m drive then ends 35–70 mm from where the robot thinks)"
  plant.odometry_yaw_error:
    uniform: [-0.02, 0.02]
    why: "… and its turns as much"
  plant.pulses:
    - step: place[holder]
      start: [0.0, 6.0]
      duration: [0.05, 0.2]
      force: [5.0, 15.0]
      probability: 0.25
      why: "someone reaching past the cell brushes the arm while it places the vessel: 5–15 N for
        0.05–0.2 s, in a quarter of the placements, any time in the first 6 s and any direction"
