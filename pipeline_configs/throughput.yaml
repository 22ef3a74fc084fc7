# Stress run: the sim board as fast as it goes, through every stage, into
# a null sink. `strainflow run pipeline_configs/throughput.yaml --duration 5`
description: sim (max rate) -> condition -> lagrange -> chain -> null
robot: robots/unlv_three_link_urdf.yaml
block_size: 1024
queue: {depth: 8, policy: block}
nodes:
  # signal_rate_hz 1000: the sim cycles a table of one period of the swing
  # (5000 scans, 2.2 MB) that stays in the caches; at the default 10 kHz it
  # is 50000 scans (22 MB), and reading it set the pace, not the stages.
  acquire:   {plugin: sim, rate_hz: max, motion: sine, signal_rate_hz: 1000}
  filter:    {plugin: condition, input: acquire}
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape}
  sink:      {plugin: null, input: rbme}
