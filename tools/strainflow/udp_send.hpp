// SPDX-License-Identifier: Apache-2.0
#pragma once
namespace sf {
int cmd_udp_send(int argc, char** argv);  // strainflow udp-send [options]
}
