# The paper's configuration #0 (Table 1): ETR 500 power car at 300 km/h in the R 5500 m / 95 mm cant curve,
# journal failure on wheelset 2 (trailing wheelset of the front bogie) at t = 0.2 s, derailment, containment
# wall 2.2 m from the track centreline, 1.65 m tall.
# The failure is a fractured journal (`failed.journal.ws2.left`): the paper's "force transmitted by the primary
# suspension set to zero" — spring, stop, axle-box guide and seat of that box all go, the free axle end can
# only strike the frame around it. The paper does not say which side; the inner (left) one is taken because
# it unloads the diagonal wheel, the leading outer (flanging) wheel, and derails the front bogie OUTWARDS,
# towards the wall; the outer journal derails it inwards (docs/validation.md, Vehicle, "Journal fracture").
# What happens with this vehicle model: wheelset 2 leaves the rails at ~0.73 s, but the free axle end is held in
# the frame opening and the bogie by the carbody (traction rod, rotation and damper end stops), so the leading
# wheelset stays on the rails and the front bogie does not swing out. THE WALL IS NEVER STRUCK: no point of
# the vehicle comes nearer than ~0.6 m to the wall's track-side face (2.05 m); F = M_tot = M* = 0. The same
# holds over the whole fracture study (inner/outer journal, failure time, 250-300 km/h, mu_g, every assumed
# play and stiffness: docs/validation.md, Vehicle, "Journal fracture study"). The wall constants below were
# calibrated when an earlier vehicle model reached the wall (it passed through its own frame); they are kept
# for the derailed-start impact study (reference_derailed.yaml) until a later issue re-derives Table 1.
# Format: docs/scenario.md.   cosim run scenarios/reference.yaml --out out/reference
name: reference
description: "Paper config #0: ETR 500, 300 km/h, R 5500 m, cant 95 mm, journal failure, DCW d = 2.2 m, h = 1.65 m"

components:
  vehicle:
    fmu: builtin:vehicle
    parameters:
      vehicle: etr500                 # scenarios/vehicles/etr500.yaml, bundled in the FMU
      model.speed: 83.33333333333333  # 300 km/h
      track.curve_radius_m: 5500.0
      track.cant_m: 0.095
      initial.start: 0                # static equilibrium + steady curving
  wall:
    fmu: builtin:wall
    parameters:
      distance: 2.2                   # d from the track centreline (outer side)
      height: 1.65
      thickness: 0.3
      curve_radius: 5500.0            # R of the track; R_w = R + d
      curve_center_x: 0.0             # the default track curves left about (0, +R)
      curve_center_y: 5500.0
      # constants the paper does not give: the values frozen on config #0 for Table 1 (docs/validation.md)
      H_c: 1.7e+9                     # N/m^1.5, calibrated on config #0 (scenarios/calibration.yaml); an effective
                                      # stiffness, 7x below the Hertz prior 1.26e10 of a rigid R = 0.1 m box face
      restitution: 0.5
      friction: 0.4
      base_height: -0.45              # m

connections:                          # the interface contract, docs/interface.md
  - {from: "vehicle.cp[*].x", to: "wall.cp[*].x"}
  - {from: "vehicle.cp[*].y", to: "wall.cp[*].y"}
  - {from: "vehicle.cp[*].z", to: "wall.cp[*].z"}
  - {from: "vehicle.cp[*].vx", to: "wall.cp[*].vx"}
  - {from: "vehicle.cp[*].vy", to: "wall.cp[*].vy"}
  - {from: "vehicle.cp[*].vz", to: "wall.cp[*].vz"}
  - {from: "wall.cp[*].Fx", to: "vehicle.cp[*].Fx"}
  - {from: "wall.cp[*].Fy", to: "vehicle.cp[*].Fy"}
  - {from: "wall.cp[*].Fz", to: "vehicle.cp[*].Fz"}

master:
  algorithm: gauss-seidel
  order: [vehicle, wall]
  step: 4.0e-4                        # largest h within 2 % of converged (docs/validation.md, convergence study)
  adaptive:                           # while no control point can reach the wall: up to 5 steps at once
    gap: wall.min_gap                 # (docs/scenario.md, "Master"); the vehicle's internal RK4 grid is the
    closing_speed: wall.max_closing_speed   # same, so its outputs are those of the fixed step bit for bit
    max_step: 2.0e-3                  # at every point both log (tests/test_adaptive_step.py)
    safety: 0.5
    min_closing_speed: 1.0
  start_time: 0.0
  stop_time: 6.0

events:
  - time: 0.2
    set: vehicle.failed.journal.ws2.left
    value: true
    description: journal fracture, inner (left) axle box of wheelset 2 (trailing wheelset of the front bogie)

logging:
  decimation: 1                       # every signal at every step ...
  decimate:                           # ... except the wall's nodal fields (648 values): every 10th (4 ms)
    "wall.node[*].*": 10
  compression: zstd
  flush_interval: 1.0
