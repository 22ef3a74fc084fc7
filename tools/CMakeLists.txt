# SPDX-License-Identifier: Apache-2.0
# The executables: the strainflow CLI and the driver conformance suite.
add_subdirectory(strainflow)
add_subdirectory(conformance)
