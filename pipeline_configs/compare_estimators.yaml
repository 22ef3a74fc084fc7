# Three shape estimators side by side on the same scans: the conditioned
# strains fan out to lagrange (the paper's), ko and modal, each followed by
# its own chain (the EECP in G, the base link's frame) and written to its
# own Estimate CSV with the sim's truth beside it.
#   strainflow run pipeline_configs/compare_estimators.yaml --duration 5
description: sim -> condition -> {lagrange, ko, modal} -> chain -> csv
robot: robots/unlv_three_link_urdf.yaml
nodes:
  acquire:     {plugin: sim, rate_hz: 2000, motion: sine, payload: 5, shoulder: 0.3, elbow: -0.6}
  filter:      {plugin: condition, input: acquire}
  shape_lag:   {plugin: lagrange, input: filter}
  rbme_lag:    {plugin: chain, input: shape_lag, variant: exact}
  csv_lag:     {plugin: csv, input: rbme_lag, path: estimate_lagrange.csv, extra: [true_l2_v, true_l3_v]}
  shape_ko:    {plugin: ko, input: filter}
  rbme_ko:     {plugin: chain, input: shape_ko, variant: exact}
  csv_ko:      {plugin: csv, input: rbme_ko, path: estimate_ko.csv, extra: [true_l2_v, true_l3_v]}
  shape_modal: {plugin: modal, input: filter}
  rbme_modal:  {plugin: chain, input: shape_modal, variant: exact}
  csv_modal:   {plugin: csv, input: rbme_modal, path: estimate_modal.csv, extra: [true_l2_v, true_l3_v]}
