# Replays a Scan CSV (docs/model.md section 6) through every stage into an
# Estimate CSV. The default input is a short sim recording shipped beside
# this file; set the files and the chain variant on the command line:
#   strainflow run pipeline_configs/replay_csv.yaml \
#     --set nodes.acquire.path=scans.csv --set nodes.csv.path=estimate.csv \
#     --set nodes.rbme.variant=exact
description: replay -> condition -> lagrange -> chain -> csv
robot: robots/unlv_three_link_urdf.yaml
nodes:
  acquire:   {plugin: replay, path: data/sample_scans.csv, speed: 0}
  filter:    {plugin: condition, input: acquire, source: strain}   # a Scan CSV holds strains
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape, variant: superposition}
  csv:       {plugin: csv, input: rbme, path: estimate.csv}
