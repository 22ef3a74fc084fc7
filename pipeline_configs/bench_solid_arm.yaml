# SPDX-License-Identifier: Apache-2.0
# A bench arm of two solid aluminium bars (robots/bench_solid_arm.yaml:
# links along their frames' -y, as Franka and KUKA write theirs), moving
# through bent poses with 1 kg held off the gripper's centre, which
# twists the bars. Simulated by sim_arm, estimated by lagrange and the
# chain of its URDF, into bench_solid_estimate.csv beside the truth.
# `strainflow run pipeline_configs/bench_solid_arm.yaml`
description: sim_arm -> lagrange -> chain -> csv, a bench arm of solid bars from its URDF
robot: robots/bench_solid_arm.yaml
block_size: 256
nodes:
  acquire:
    plugin: sim_arm
    rate_hz: 1000
    motion: poses
    pose_time: 0.5
    # yaw pitch_1 pitch_2 [payload kg]
    poses: ["0 0 0", "0.5 0.4 -0.9", "-1.0 -0.6 1.2 0.5", "2.0 1.2 -2.0 1.5"]
    payload: 1
    payload_offset: [0.04, 0.0, 0.02]
  shape: {plugin: lagrange, input: acquire}
  rbme:  {plugin: chain, input: shape, variant: exact}
  csv:   {plugin: csv, input: rbme, path: bench_solid_estimate.csv, extra: [true_x, true_y, true_z, true_dx, true_dy, true_dz]}
