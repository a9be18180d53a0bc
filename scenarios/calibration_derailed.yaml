# The derailed start's calibration on config #0 ONLY (docs/validation.md, "Table 1 of the paper"), run before the
# wall's H_c was calibrated on the journal-fracture run (scenarios/calibration.yaml); the stages below ran at the
# Hertz prior H_c = 1.26e10 and chose the start (yaw, lateral speed) and h_b. The base is the derailed-start
# impact study (reference_derailed.yaml; its offset was 0.9 m when the wall was struck on its centre line, 0.75 m
# since the points strike its face, the same 0.15 m gap). Unknowns scanned here: the yaw angle and lateral speed of the derailed start (they stand
# in for the derailment phase the paper does not report and set the impact angle and speed); the values chosen are frozen in reference_derailed.yaml, the base of scenarios/table1_derailed.yaml.
#   cosim sweep scenarios/calibration_derailed.yaml --workers 2
# Stages run (01:30-01:40 UTC), each by editing the grid below:
#   1: vehicle.initial.yaw [0, 0.005, 0.01, 0.02] x vehicle.initial.lateral_speed [0.5, 1.0]  -> yaw 0
#   2: yaw 0, lateral_speed [0.2, 0.3, 0.4, 0.5] (this file as committed)                     -> 0.4 m/s
#   3: yaw 0, speed 0.4, wall.base_height [-0.4, -0.45]                                       -> -0.45 m
#   4: yaw 0, vehicle.initial.lateral_offset 0.6 (clears a wall at 1.9 m), speed [0.4, 0.8] x
#      base_height [-0.5, -0.45] -> F(#0) 960-1027 kN: not adopted (docs/validation.md)
name: calibration_derailed
description: "Config #0 (d = 2.2 m, h_w = 1.65 m) over the derailed start's yaw angle and lateral speed (e = 0.5, mu = 0.4, h_b = -0.5 m)"
base: reference_derailed.yaml
reference_label: paper
set:
  master.step: 4.0e-4                  # the converged macro step (convergence study)
  wall.H_c: 1.26e10                    # Hertz prior: axle-box face R = 0.1 m on concrete (docs/validation.md)
grid:                                  # stage 1 (out/calibration3): yaw [0, 0.005, 0.01, 0.02] x speed [0.5, 1.0]
  vehicle.initial.yaw: [0.0]           # stage 2: yaw 0 (smallest F), speed refined
  vehicle.initial.lateral_speed: [0.2, 0.3, 0.4, 0.5]
cases:
  - name: "0"
    reference: {peak_impact_force_N: 435.0e3, peak_M_tot_Nm: 886.0e3, peak_M_star_Nm_per_m: 181.0e3}
columns: [peak_impact_force_N, peak_M_tot_Nm, peak_M_star_Nm_per_m, first_impact_time_s, first_impact_xw_m,
          derailed]
