# The acquisition node: the board (here the sim) published as raw scan
# blocks over DDS, reliable, for dds_estimate.yaml on any machine of the
# domain. Keep it on this machine with
#   export CYCLONEDDS_URI=file://$PWD/pipeline_configs/cyclonedds-loopback.xml
description: sim -> dds (raw scan blocks)
robot: robots/unlv_three_link_urdf.yaml
block_size: 100
max_latency_us: 5000
nodes:
  acquire: {plugin: sim, rate_hz: 1000, motion: sine, payload: 5}
  publish: {plugin: dds, input: acquire, topic: raw, profile: reliable, robot_id: 1, scans_per_sample: 100,
            extra: [true_l2_u, true_l2_v, true_l2_w, true_l3_u, true_l3_v, true_l3_w]}
