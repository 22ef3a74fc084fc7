# The estimation node: raw scan blocks from DDS (dds_acquire.yaml) through
# the estimator, the end-effector state published back on DDS, one sample
# per scan. `strainflow echo state` shows it.
description: dds_in -> condition -> lagrange -> chain -> dds (state)
robot: robots/unlv_three_link_urdf.yaml
block_size: 100
max_latency_us: 5000
nodes:
  acquire:   {plugin: dds_in, robot_id: 1, profile: reliable,
              extra: [true_l2_u, true_l2_v, true_l2_w, true_l3_u, true_l3_v, true_l3_w]}
  filter:    {plugin: condition, input: acquire}
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape, variant: exact}
  publish:   {plugin: dds, input: rbme, topic: state, profile: reliable, robot_id: 1}
