# Design loads from the JOURNAL FRACTURE itself: a Monte-Carlo design over which journal of the front bogie
# fails and when, the running speed, the ground friction mu_g, the curve radius and cant, and every assumed play
# and stiffness of the bogie within the range stated for it in scenarios/vehicles/etr500.yaml ("range tried"),
# on the paper's configuration #0.
#   cosim sweep scenarios/design_loads_fracture.yaml --workers 2   (64 runs of 6 s simulated, ~70 s each)
# With the present vehicle the fractured journal derails wheelset 2 but no layout of Table 1 is struck
# (docs/validation.md, Vehicle, "Journal fracture study"), so this design is expected to give P(impact) near 0
# with its Clopper-Pearson bound; it is shipped and checked (tests/test_montecarlo_files.py), not run in CI.
# Ranges and sources:
# - mu_g (vehicle.contact.ground_friction): 0.3-0.5, the range assumed in vehicle_component/contact/params.py;
# - curve radius R: one input written to the vehicle's track (track.curve_radius_m) and to the wall's curve
#   (wall.curve_radius and wall.curve_center_y: the centre (0, +R) of the default left curve starting at the
#   origin, docs/interface.md section 4), so the wall stays at d from the track it runs on. 5450-7000 m: the
#   lower end is the smallest radius at which the paper's cant (95 mm) keeps the cant deficiency
#   I = 11.8 V^2/R - D (mm; V in km/h, R in m) within 100 mm at 300 km/h, the limit for 250 < V <= 300 km/h of
#   the TSI INF (Regulation (EU) 1299/2014, Table 7) and EN 13803; the upper end is assumed (the large radii of
#   300 km/h lines, e.g. 7000 m where mixed traffic is designed for);
# - cant D (vehicle.track.cant_m): 95-160 mm: from the paper's value to the recommended limit for ballasted
#   plain line of EN 13803 (160 mm; 180 mm the maximum); every (R, D) of the two ranges keeps I <= 100 mm at
#   300 km/h and the cant excess D - 11.8 V^2/R at 250 km/h below 55 mm.
name: design_loads_fracture
description: >
  Config #0 from the journal fracture: which front-bogie journal fails and when, speed 250-300 km/h, mu_g
  0.3-0.5, curve radius 5450-7000 m (track and wall together), cant 95-160 mm and the bogie's assumed plays and
  stiffnesses over their stated ranges.
base: reference.yaml
reference_label: paper
samples:
  n: 64
  seed: 17
  design: sobol
  inputs:
    event[1].set: {choice: [vehicle.failed.journal.ws1.left, vehicle.failed.journal.ws1.right,
                            vehicle.failed.journal.ws2.left, vehicle.failed.journal.ws2.right]}
    event[1].time: {uniform: [0.1, 0.5]}
    vehicle.model.speed: {uniform: [69.44444444444444, 83.33333333333333]}
    vehicle.contact.ground_friction: {uniform: [0.3, 0.5]}
    curve_radius:
      uniform: [5450.0, 7000.0]
      sets:
        vehicle.track.curve_radius_m: value
        wall.curve_radius: value
        wall.curve_center_y: value      # centre (0, +R): the default left curve starting at the origin
    vehicle.track.cant_m: {uniform: [0.095, 0.160]}
    vehicle.axlebox_envelope.clearance_x: {uniform: [0.10, 0.20]}
    vehicle.axlebox_envelope.clearance_y: {uniform: [0.05, 0.15]}
    vehicle.axlebox_envelope.clearance_z_up: {uniform: [0.071, 0.35]}
    vehicle.axlebox_envelope.stiffness: {uniform: [3.0e7, 3.0e8]}
    vehicle.axlebox_envelope.friction: {uniform: [0.2, 0.6]}
    vehicle.traction_rod.stiffness: {uniform: [2.0e6, 1.0e7]}
    vehicle.rotation_stop.clearance: {uniform: [0.04, 0.08]}
    vehicle.rotation_stop.stiffness: {uniform: [2.0e6, 1.0e7]}
    vehicle.yaw_damper.stroke: {uniform: [0.05, 0.10]}
    vehicle.damper_end.stiffness: {uniform: [5.0e6, 2.0e7]}
    vehicle.secondary_stop.clearance: {uniform: [0.04, 0.06]}
cases:
  - name: "0"
    description: the paper's reference layout
    set: {wall.height: 1.65, wall.rows: 3, wall.distance: 2.2}
    reference: {peak_impact_force_N: 435.0e3, peak_M_tot_Nm: 886.0e3, peak_M_star_Nm_per_m: 181.0e3}
