# strainflow calibration: apply it with the graph's top-level `calibration:` key.
strainflow_calibration: 1
created: "2026-12-18T07:00:00Z"
tool: "strainflow 0.1.0 calibrate"
robot: {file: "/rig/arm.yaml", sha256: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa}
inputs:
  recording: {file: "/rig/poses.sfrec", sha256: bbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbb}
  references: {file: "/rig/refs.csv", sha256: cccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccc}
fit: ["gains", "stations"]
estimator: "lagrange"
chain: "exact"
residuals: {poses: 40, eecp_rms_mm_after: 0.125}
held:
  - {parameter: "l2 station 1", standard_error: 0.0025}
geometry:
  l2: {gage_sets: [0.1, 0.45, 0.8], gage_sets_se: [0.001, 0.002, 0.003], torsion_depth: 0.0205}
channels:
  l2_s1_g1: {gain: 1.01, gain_se: 0.002, offset: -1e-05, offset_se: 3e-06}
  "a: b": {offset: 2e-05}
joints:
  elbow: {offset: 0.004, se: 5e-04}
