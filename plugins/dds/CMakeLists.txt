# SPDX-License-Identifier: Apache-2.0
# The dds sink; the topic types and helpers are in formats/dds.
strainflow_add_plugin(dds SOURCES dds_sink.cpp LIBS strainflow::dds)
