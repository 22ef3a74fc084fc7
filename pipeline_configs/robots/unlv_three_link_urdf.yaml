# SPDX-License-Identifier: Apache-2.0
# The paper's arm (the default robot), in the form any arm is described
# in (docs/robots.md): its URDF and this sidecar. unlv_three_link.yaml is
# the same robot, number for number, in the paper's own older form; a
# graph naming either gives the same estimates, bit for bit.
name: unlv_three_link
urdf: unlv_three_link.urdf
up: y                          # G, the URDF's base link, has y up (docs/model.md section 1)
eecp: {link: end_effector, offset: [0.150, 0.0, 0.0]}
flexible:
  l2:                          # length: 1.000 m, the distance to the elbow
    gage_sets: [0.10, 0.40, 0.70]
    rosette_x: 0.50
    # A 2 in square steel tube, 1/8 in wall. torsion_depth: the paper's
    # lever, its side (Bredt's for this tube, the default, is 0.047625 m).
    section: {y: 0.0508, z: 0.0508, torsion_depth: 0.0508, wall: 0.003175}
    next_joint: pinned         # the tip rotation thz of link 2 does not turn link 3
  l3:                          # 0.900 m, to the wrist
    gage_sets: [0.09, 0.36, 0.63]
    rosette_x: 0.45
    section: {y: 0.0508, z: 0.0508, torsion_depth: 0.0508, wall: 0.003175}
material:
  E: 200.0e9                   # Pa
  G: 77.0e9                    # Pa
  poisson: 0.30
  density: 7850                # kg/m^3
# Hydraulic actuators, used only when a chain node sets actuators: true.
actuators:
  ab: {joint: shoulder, a: 0.30, b: 0.45, psi0: 1.20, sign: 1}
  de: {joint: elbow, a: 0.25, b: 0.40, psi0: 1.40, sign: 1}
