# SPDX-License-Identifier: Apache-2.0
# A planar two-link arm, both links flexible aluminium bars (docs/robots.md).
name: planar_two_link
urdf: planar_two_link.urdf
eecp: {link: tool, offset: [0.05, 0.0, 0.0]}   # the gripper's centre, 5 cm past the tool mount
flexible:
  upper:                        # 0.60 m to the elbow
    gage_sets: [0.06, 0.24, 0.42]
    rosette_x: 0.30
    section: {y: 0.030, z: 0.012}   # a 30 x 12 mm bar, on edge: 30 mm in the arm's plane
    next_joint: rigid           # (the default) the elbow's encoder reads against the deflected tip
  fore:                         # 0.45 m to the tool mount
    gage_sets: [0.045, 0.18, 0.315]
    rosette_x: 0.22
    section: {y: 0.025, z: 0.010}
material: {E: 69.0e9, G: 26.0e9, poisson: 0.33, density: 2700}   # 6061-T6
