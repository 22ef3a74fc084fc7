# SPDX-License-Identifier: Apache-2.0
# A UR-style six-axis arm (robots/ur_style_arm.yaml, from a URDF written
# the way Universal Robots publish theirs: links along their frames' +z,
# the elbow and wrists offset sideways), its upper arm and forearm
# flexible, moving through bent poses with 2 kg held off the gripper's
# centre: the URDF's link masses and the payload bend and twist both
# links. Simulated by sim_arm, estimated by lagrange and the chain of its
# URDF, into ur_style_estimate.csv beside the simulator's truth.
# `strainflow run pipeline_configs/ur_style_arm.yaml`
description: sim_arm -> lagrange -> chain -> csv, a UR-style arm from its URDF
robot: robots/ur_style_arm.yaml
block_size: 256
nodes:
  acquire:
    plugin: sim_arm
    rate_hz: 1000
    motion: poses
    pose_time: 0.5
    # shoulder_pan shoulder_lift elbow wrist_1 wrist_2 wrist_3 [payload kg]
    poses: ["0 0 0 0 0 0 2", "0.4 -0.6 0.9 -0.5 0.3 0", "-0.8 -1.2 1.6 0.7 -0.4 1.0", "1.2 0.3 -0.8 0.2 1.1 -0.5 1"]
    payload: 2
    payload_offset: [0.03, 0.02, -0.04]
  shape: {plugin: lagrange, input: acquire}
  rbme:  {plugin: chain, input: shape, variant: exact}
  csv:   {plugin: csv, input: rbme, path: ur_style_estimate.csv, extra: [true_x, true_y, true_z, true_dx, true_dy, true_dz]}
