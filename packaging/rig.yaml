# A rig for the strainflow@ service: copy it to /etc/strainflow/RIG.yaml,
# with the robot file beside it under robots/ (docs/deployment.md). Every raw scan is recorded; the estimate goes to a CSV. The
# service's user may write under /var/lib/strainflow only.
description: sim -> record (every raw scan); condition -> lagrange -> chain -> csv
robot: robots/unlv_three_link_urdf.yaml
nodes:
  acquire:   {plugin: sim, rate_hz: 1000, motion: sine, shoulder: 0.3, elbow: -0.6, payload: 5}
  rec:       {plugin: record, input: acquire, path: /var/lib/strainflow/rig.sfrec}
  filter:    {plugin: condition, input: acquire, sample_rate_hz: 1000, lowpass_hz: 200}
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape, variant: exact}
  csv:       {plugin: csv, input: rbme, path: /var/lib/strainflow/rig.csv}
