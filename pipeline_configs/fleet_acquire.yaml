# A fleet's acquisition: `strainflow run fleet_acquire.yaml --robots 1-16`
# runs one simulated arm per id, each publishing its raw scan blocks (keyed
# by robot_id) in a partition of its own, arm<id>, so that each estimator
# receives only the arms it estimates (fleet_estimate.yaml). Each arm waits
# (up to 5 s) for its estimator before it starts: nothing is published to
# no one.
description: sim -> dds (raw scan blocks), one pipeline per --robots id
robot: robots/unlv_three_link_urdf.yaml
block_size: 100
max_latency_us: 5000
nodes:
  acquire: {plugin: sim, rate_hz: 1000, motion: sine, payload: 5}
  publish: {plugin: dds, input: acquire, topic: raw, profile: reliable, robot_id: 1, partition: 'arm{robot}',
            scans_per_sample: 100, wait_readers: 1}
