// SPDX-License-Identifier: Apache-2.0
// The HDF5 layout's pieces shared by the writer (hdf5_write.cpp) and the
// parser (hdf5_parse.cpp): its constants and libhdf5 helpers.
#pragma once

#include <hdf5.h>

#include <string>
#include <vector>

namespace sf::h5 {

constexpr hsize_t kChunkRows = 4096;
constexpr int kDeflateLevel = 1;  // docs/recordings.md says why
constexpr const char* kFormat = "strainflow-hdf5 1";
inline const char* const kGroups[] = {"time", "strains", "joints", "estimates", "other"};

inline bool starts(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }

// A variable-length UTF-8 string attribute.
void put_attr(hid_t obj, const char* name, const std::string& value);
// "" when absent.
std::string get_attr(hid_t obj, const char* name);
// A 1-D array of variable-length UTF-8 strings, and back (an array, or
// the one comma-joined string files were written with before; throws
// naming the attribute when it is neither).
void put_list_attr(hid_t obj, const char* name, const std::vector<std::string>& values);
std::vector<std::string> get_list_attr(hid_t obj, const char* name);
// An extendible, chunked, compressed dataset of `cols` columns (0: 1-D).
hid_t make_dataset(hid_t file, const char* name, hid_t type, hsize_t cols);
// Rows [at, at+rows) of the dataset, written from or read into `data`.
void rows_io(hid_t d, hid_t mem_type, hsize_t at, hsize_t rows, hsize_t cols, const void* in, void* out);
// Appends `rows` rows of `data` to the dataset.
void append(hid_t d, hid_t mem_type, hsize_t at, hsize_t rows, hsize_t cols, const void* data);
void read_rows(hid_t d, hid_t mem_type, hsize_t at, hsize_t rows, hsize_t cols, void* data);

// Silences HDF5's own error stack printing while we report by exception.
struct Quiet {
  Quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};

}  // namespace sf::h5
