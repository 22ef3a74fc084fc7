# SPDX-License-Identifier: Apache-2.0
# ur_style_arm.urdf with its upper arm and forearm flexible: the sidecar a
# lab writes for a published URDF (docs/robots.md, "A published URDF").
# Neither link says its length, axis or twist lever: each beam runs along
# the axis of its frame its next joint lies mostly along (+z here), as far
# as that joint's component along it (0.425 m, 0.39225 m); the elbow's
# sideways offset (-0.1197 m along y) is a rigid lever at the upper arm's
# tip. The URDF's masses load the arm: each flexible link's along it, the
# wrists' at their centres of mass.
name: ur_style_arm
urdf: ur_style_arm.urdf
eecp: {link: ee_link, offset: [0.05, 0.0, 0.0]}   # a gripper's centre, 5 cm out
flexible:
  upper_arm_link:
    channel: upper
    gage_sets: [0.06, 0.20, 0.34]
    rosette_x: 0.25
    # The beam's frame: x along the link's +z, y its +y (the joints' axis),
    # z its -x: gravity bends it about y, toward its z faces, so the
    # section's deeper side runs along z.
    section: {y: 0.030, z: 0.050, wall: 0.002}   # 50 x 30 x 2 mm aluminium tube
  forearm_link:
    channel: fore
    gage_sets: [0.05, 0.18, 0.31]
    rosette_x: 0.22
    section: {y: 0.025, z: 0.040, wall: 0.002}
material: {E: 69.0e9, G: 26.0e9, poisson: 0.33, density: 2700}   # 6061-T6
