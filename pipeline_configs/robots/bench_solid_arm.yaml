# SPDX-License-Identifier: Apache-2.0
# bench_solid_arm.urdf with both bars flexible (docs/robots.md, "A
# published URDF"): solid rectangular sections, so the twist's lever is
# Saint-Venant's for the rectangle; no length, axis or torsion_depth is
# given. Each beam runs along its frame's -y (where its next joint lies);
# the beam's frame then has its y along the link's +x (the joints' axis)
# and its z along the link's +z, so gravity bends each bar toward its z
# faces: the section's deep side is z. Bar 1's URDF mass (0.9 kg) loads
# it along its length; bar 2 has none, so its density times its section
# does; the hand's 1.2 kg hangs at its centre of mass.
name: bench_solid_arm
urdf: bench_solid_arm.urdf
eecp: {link: hand, offset: [0.0, -0.10, 0.0]}   # the gripper's centre
flexible:
  bar_1:
    gage_sets: [0.08, 0.25, 0.42]
    rosette_x: 0.30
    section: {y: 0.012, z: 0.030}   # a 30 x 12 mm bar, solid, 30 mm deep
  bar_2:
    gage_sets: [0.06, 0.20, 0.34]
    rosette_x: 0.24
    section: {y: 0.010, z: 0.025}
material: {E: 69.0e9, G: 26.0e9, poisson: 0.33, density: 2700}   # 6061-T6
