// SPDX-License-Identifier: Apache-2.0
#pragma once
namespace sf {
int cmd_calibrate(int argc, char** argv);  // strainflow calibrate --robot R --recording REC --references CSV
}
