# A planar two-link arm of aluminium bars (robots/planar_two_link.yaml,
# from its URDF), swinging in the horizontal plane with 2 kg in the
# gripper: gravity bends both links out of that plane. Simulated by
# sim_arm, estimated by lagrange and the chain of its URDF, into
# planar_estimate.csv beside the simulator's truth.
# `strainflow run pipeline_configs/planar_two_link.yaml`
description: sim_arm -> lagrange -> chain -> csv, a planar two-link arm from its URDF
robot: robots/planar_two_link.yaml
block_size: 256
nodes:
  acquire: {plugin: sim_arm, rate_hz: 1000, motion: sine, amplitude: 0.6, frequency: 0.25, payload: 2}
  shape:   {plugin: lagrange, input: acquire}
  rbme:    {plugin: chain, input: shape, variant: exact}
  csv:     {plugin: csv, input: rbme, path: planar_estimate.csv, extra: [true_x, true_y, true_z, true_dz]}
