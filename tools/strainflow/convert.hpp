// SPDX-License-Identifier: Apache-2.0
#pragma once
namespace sf {
int cmd_convert(int argc, char** argv);  // strainflow convert IN OUT
}
