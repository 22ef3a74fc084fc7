# The demo: the simulated arm swinging under a 5 kg payload, through every
# stage, into estimate.csv. `strainflow run pipeline_configs/demo.yaml`
description: sim -> condition -> lagrange -> chain -> csv
robot: robots/unlv_three_link_urdf.yaml
block_size: 256
max_latency_us: 2000
nodes:
  acquire:   {plugin: sim, rate_hz: 1000, motion: sine, shoulder: 0.3, elbow: -0.6, payload: 5}
  filter:    {plugin: condition, input: acquire}
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape, variant: superposition}
  csv:       {plugin: csv, input: rbme, path: estimate.csv, extra: [true_l2_v, true_l3_v]}
