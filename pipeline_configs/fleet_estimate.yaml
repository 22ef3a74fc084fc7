# A fleet's estimation: `strainflow run fleet_estimate.yaml --robots 1-8`
# estimates arms 1..8 (a second process takes 9-16), each from its own
# partition arm<id>, and publishes every arm's state on the default
# partition, keyed by robot_id: `strainflow echo state` sees the fleet,
# `strainflow monitor` every pipeline run with --stats-dds.
description: dds_in -> condition -> lagrange -> chain -> dds (state), one pipeline per --robots id
robot: robots/unlv_three_link_urdf.yaml
block_size: 100
max_latency_us: 5000
nodes:
  acquire:   {plugin: dds_in, robot_id: 1, partition: 'arm{robot}', profile: reliable}
  filter:    {plugin: condition, input: acquire}
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape, variant: exact}
  publish:   {plugin: dds, input: rbme, topic: state, profile: reliable, robot_id: 1}
