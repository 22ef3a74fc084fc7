# A lab's own board on a USB serial port: a microcontroller with bridge
# ADCs (examples/firmware/strain_board/strain_board.ino: nine ADS1256, a
# Teensy) printing one line a scan after a header naming its columns,
# for the planar two-link arm (robots/planar_two_link.yaml): its two
# joint encoders in radians and the 36 gage and rosette elements in ADC
# counts, turned into strain by one scale: a quarter bridge at 5 V, gage
# factor 2.0, the ADS1256 at PGA 64 with a 2.5 V reference (+-2 Vref / 64
# over 2^23 counts): 4 * (5 / 64 / 2^23) / (2.0 * 5) = 3.7253e-9 per
# count. The encoders' columns keep scale 1. The estimate goes to
# serial_estimate.csv. `strainflow doctor` checks the port first;
# docs/serial-boards.md has the wire formats, these keys, and what each
# counter in the run's summary means.
# `strainflow run pipeline_configs/serial_board.yaml`
description: serial (text) -> lagrange -> chain -> csv, the planar arm's own board
robot: robots/planar_two_link.yaml
block_size: 16
nodes:
  acquire:
    plugin: serial
    device: /dev/ttyACM0
    format: text
    scale: 3.7253e-9
    column_scale: {shoulder: 1, elbow: 1}
  shape: {plugin: lagrange, input: acquire}
  rbme:  {plugin: chain, input: shape, variant: exact}
  csv:   {plugin: csv, input: rbme, path: serial_estimate.csv}
