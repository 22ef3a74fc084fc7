// SPDX-License-Identifier: Apache-2.0
// The HDF5 side of a Reader (hdf5_scans.cpp runs it in a child process):
// libhdf5 opens the file, and every dataset is checked before it is read.
#pragma once

#include <strainflow/hdf5_scans.hpp>

#include <hdf5.h>

#include <string>
#include <utility>
#include <vector>

namespace sf::h5 {

// The HDF5 side of a Reader: runs in the reader's child process.
struct Parser {
  explicit Parser(const std::string& path);
  ~Parser() { close(); }
  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;
  rec::ReadStatus next(rec::BlockData& out);

  std::string path;
  uint64_t file_bytes = 0;
  rec::Header h;
  hid_t file = -1, seq = -1, tns = -1, flags = -1;
  std::vector<std::pair<hid_t, std::vector<size_t>>> sets;  // dataset, its columns' positions in the recording
  hsize_t rows = 0, at = 0;
  std::vector<double> buf;
  void close() {
    for (auto& s : sets) H5Dclose(s.first);
    sets.clear();
    for (hid_t* d : {&seq, &tns, &flags})
      if (*d >= 0) H5Dclose(*d), *d = -1;
    if (file >= 0) H5Fclose(file), file = -1;
  }
  [[noreturn]] void refuse(const std::string& name, const std::string& why) const {
    throw std::runtime_error(path + ": " + name + " " + why);
  }
  // The dataset at `name` if the file has one (-1 if not): refused unless
  // it is a hard link to a dataset of `rank` whose data is in this file.
  hid_t open_checked(const std::string& name, int rank, hsize_t dims[2], bool required);
  std::vector<std::string> list_attr(hid_t obj, const char* attr, const std::string& where) const;
  // Rows [at, at + n) of a 1-D dataset, every conversion exception an error.
  void read_exact(hid_t d, const char* name, hid_t mem_type, hsize_t n, void* out);
};

}  // namespace sf::h5
