# Stress run: the sim board as fast as it goes, through every stage, into
# a null sink. `strainflow run pipeline_configs/throughput.yaml --duration 5`
description: sim (max rate) -> condition -> lagrange -> chain -> null
robot: robots/unlv_three_link_urdf.yaml
block_size: 1024
queue: {depth: 8, policy: block}
nodes:
  acquire:   {plugin: sim, rate_hz: max, motion: sine}
  filter:    {plugin: condition, input: acquire}
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape}
  sink:      {plugin: null, input: rbme}
