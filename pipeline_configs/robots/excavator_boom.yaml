# SPDX-License-Identifier: Apache-2.0
# An excavator-style manipulator of four joints, boom and stick flexible,
# driven by hydraulic cylinders (docs/robots.md).
name: excavator_boom
urdf: excavator_boom.urdf
base_link: track
eecp: {link: bucket_tip}
flexible:
  boom:                           # 2.20 m to the stick's pin
    gage_sets: [0.30, 0.90, 1.50, 1.90]
    rosette_x: 1.10
    # The boom bends in its vertical plane, about its y (the joints'
    # axis), toward its z faces: 0.16 m deep along z, 0.12 m wide.
    section: {y: 0.12, z: 0.16, wall: 0.008}
    next_joint: pinned            # the stick's sensor spans its pin, as the paper's elbow's does
  stick:                          # 1.30 m to the bucket's pin
    gage_sets: [0.15, 0.55, 0.95]
    rosette_x: 0.70
    section: {y: 0.10, z: 0.12, wall: 0.006}
    next_joint: pinned
material: {E: 205.0e9, G: 79.0e9, poisson: 0.29, density: 7850}   # S355 structural steel
# Cylinder strokes, channels act_boom and act_stick.
actuators:
  boom: {joint: boom, a: 0.55, b: 1.10, psi0: 0.9, sign: 1}
  stick: {joint: stick, a: 0.40, b: 0.95, psi0: 1.3, sign: -1}
