// SPDX-License-Identifier: Apache-2.0
// Scans from any file strainflow reads: a recording (.sfrec), an MCAP file,
// an HDF5 file (.h5), each known by its content, or a Scan CSV (by its
// .csv name). What convert and the Python module read through.
#pragma once

#include <strainflow/recording.hpp>

#include <memory>
#include <string>

namespace sf {

// Throws naming the file when it is none of these, or cannot be read.
// `salvage` applies to .sfrec recordings and to finished MCAP files (their
// summary indexes the chunks to read on from).
std::unique_ptr<rec::BlockSource> open_scans(const std::string& path, bool salvage = false);

// A Scan CSV alone (no acquisition times or flags: they read as 0).
std::unique_ptr<rec::BlockSource> open_scan_csv(const std::string& path);

}  // namespace sf
