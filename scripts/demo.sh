#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The demo: install, build (Release, into build/), and run the demo graph:
# the simulated arm swinging with a 5 kg payload, estimated through every
# stage into estimate.csv, for 5 seconds, with the live view on
# http://127.0.0.1:8765/ (DEMO_VIEW=PORT or ADDR:PORT to move it).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh build
build/bin/strainflow validate pipeline_configs/demo.yaml
build/bin/strainflow run pipeline_configs/demo.yaml --duration "${DEMO_SECONDS:-5}" --stats-json build/demo-stats.json \
  --view "${DEMO_VIEW:-8765}"
echo
echo "first rows of estimate.csv (EECP position, deflection, rotation in G; link tips; flags; sim truth):"
head -n 4 estimate.csv | cut -c1-200
