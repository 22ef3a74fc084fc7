# The paper's arm in its own older form (docs/model.md section 7), read
# through an adapter into the one robot model: unlv_three_link_urdf.yaml
# (its URDF and sidecar, the default robot) is the same arm and replaces
# it. The flexible three-link hydraulic arm of the reference paper, with
# illustrative dimensions (the paper gives none beyond actuator angles).
# SI units throughout.
name: unlv_three_link
base:
  position: [0.0, 0.60, 0.0]   # shoulder B in the arm plane P, m
joint2: pinned                 # the tip rotation thz of link 2 does not turn link 3
links:
  l2:
    length: 1.000
    gage_sets: [0.10, 0.40, 0.70]
    rosette_x: 0.50
    section: {h: 0.0508, b: 0.0508, torsion_depth: 0.0508, wall: 0.003175}  # 2 in square steel tube, 1/8 in wall
  l3:
    length: 0.900
    gage_sets: [0.09, 0.36, 0.63]
    rosette_x: 0.45
    section: {h: 0.0508, b: 0.0508, torsion_depth: 0.0508, wall: 0.003175}
end_effector:
  length: 0.150
  angle: 0.0                   # phi3 - phi2, rad (rigid wrist)
material:
  E: 200.0e9                   # Pa
  G: 77.0e9                    # Pa
  poisson: 0.30
  density: 7850                # kg/m^3
# Hydraulic actuators, used only when a chain node sets actuators: true.
# Illustrative attachment geometry (docs/model.md section 5).
actuators:
  ab: {a: 0.30, b: 0.45, psi0: 1.20, sign: 1}
  de: {a: 0.25, b: 0.40, psi0: 1.40, sign: 1}
