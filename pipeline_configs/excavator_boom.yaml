# An excavator-style arm of five joints (robots/excavator_boom.yaml, from
# its URDF): swing, boom, stick and bucket moving together, 150 kg in the
# bucket, boom and stick flexible steel boxes. Simulated by sim_arm,
# estimated by poly (the boom has four gage sets) and the chain of its URDF into excavator_estimate.csv.
# `strainflow run pipeline_configs/excavator_boom.yaml`
description: sim_arm -> poly -> chain -> csv, an excavator-style arm from its URDF
robot: robots/excavator_boom.yaml
block_size: 256
nodes:
  acquire: {plugin: sim_arm, rate_hz: 1000, motion: sine, amplitude: 0.4, frequency: 0.1, payload: 150,
            joints: {boom: 0.3, stick: -0.2}}
  shape:   {plugin: poly, input: acquire}
  rbme:    {plugin: chain, input: shape, variant: exact}
  csv:     {plugin: csv, input: rbme, path: excavator_estimate.csv, extra: [true_x, true_y, true_z, true_dz]}
