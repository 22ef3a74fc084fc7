# Accuracy against the simulator's own truth: the sim board with noise off
# in a static pose under a payload, conditioned, estimated (lagrange, exact
# chain: the EECP in G, the base link's frame) and written with the truth
# channels beside the estimate. Change the pose, payload or noise with --set, e.g.
#   strainflow run pipeline_configs/sim_accuracy.yaml --scans 1000 \
#     --set nodes.acquire.elbow=1.2 --set nodes.acquire.payload=20
# An off-plane payload (--set nodes.acquire.payload_offset=0.3) twists the
# links: with the paper's torsion_depth = h the twist reads (h - t)/h of
# Bredt's; a robot file with torsion_depth = h - t makes it exact.
description: sim (static, truth) -> condition -> lagrange -> chain exact -> csv
robot: robots/unlv_three_link_urdf.yaml
nodes:
  acquire:   {plugin: sim, rate_hz: max, motion: hold, shoulder: 0.3, elbow: -0.6, yaw: 0.4, payload: 10, noise: 0}
  filter:    {plugin: condition, input: acquire}
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape, variant: exact}
  csv:       {plugin: csv, input: rbme, path: sim_accuracy.csv,
              extra: [true_x, true_y, true_z, true_dx, true_dy, true_dz]}
