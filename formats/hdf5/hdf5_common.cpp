// SPDX-License-Identifier: Apache-2.0
#include "hdf5_common.hpp"

#include <strainflow/recording.hpp>

#include <cstring>
#include <stdexcept>

namespace sf::h5 {

// A variable-length UTF-8 string attribute.
void put_attr(hid_t obj, const char* name, const std::string& value) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = value.c_str();
  const herr_t rc = a < 0 ? -1 : H5Awrite(a, type, &p);
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  if (rc < 0) throw std::runtime_error(std::string("HDF5: cannot write attribute '") + name + "'");
}

// A 1-D array of variable-length UTF-8 strings (what h5py gives as a list
// of str and MATLAB's h5readatt as a cell array).
void put_list_attr(hid_t obj, const char* name, const std::vector<std::string>& values) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hsize_t n = values.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  std::vector<const char*> p;
  for (const auto& v : values) p.push_back(v.c_str());
  const hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t rc = a < 0 ? -1 : H5Awrite(a, type, p.data());
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  if (rc < 0) throw std::runtime_error(std::string("HDF5: cannot write attribute '") + name + "'");
}

// A list attribute: an array of strings, or (files written before) one
// comma-joined string. Throws naming the attribute when it is neither.
std::vector<std::string> get_list_attr(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return {};
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  const hid_t space = H5Aget_space(a);
  const hid_t ft = H5Aget_type(a);
  const int rank = H5Sget_simple_extent_ndims(space);
  hsize_t n = 0;
  if (rank == 1) H5Sget_simple_extent_dims(space, &n, nullptr);
  const bool vlen = H5Tget_class(ft) == H5T_STRING && H5Tis_variable_str(ft) > 0;
  H5Sclose(space);
  if (rank == 0) {
    H5Tclose(ft);
    H5Aclose(a);
    return rec::split_list(get_attr(obj, name));
  }
  constexpr hsize_t kMost = 1u << 20;  // channels a file may name
  if (rank != 1 || !vlen || n > kMost) {
    H5Tclose(ft);
    H5Aclose(a);
    throw std::runtime_error(std::string("its attribute '") + name +
                             "' is neither a list of variable-length strings nor one string");
  }
  std::vector<char*> p(n, nullptr);
  const hid_t mt = H5Tcopy(H5T_C_S1);
  H5Tset_size(mt, H5T_VARIABLE);
  H5Tset_cset(mt, H5Tget_cset(ft));
  const herr_t rc = n ? H5Aread(a, mt, p.data()) : 0;
  std::vector<std::string> out;
  for (char* s : p) {
    out.emplace_back(s ? s : "");
    if (s) H5free_memory(s);
  }
  H5Tclose(mt);
  H5Tclose(ft);
  H5Aclose(a);
  if (rc < 0) throw std::runtime_error(std::string("its attribute '") + name + "' does not read");
  return out;
}

// "" when absent.
std::string get_attr(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return "";
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  const hid_t ft = H5Aget_type(a);
  std::string out;
  if (H5Tget_class(ft) == H5T_STRING) {
    if (H5Tis_variable_str(ft) > 0) {
      const hid_t mt = H5Tcopy(H5T_C_S1);
      H5Tset_size(mt, H5T_VARIABLE);
      H5Tset_cset(mt, H5Tget_cset(ft));
      char* p = nullptr;
      if (H5Aread(a, mt, &p) >= 0 && p) {
        out = p;
        H5free_memory(p);
      }
      H5Tclose(mt);
    } else {
      const size_t n = H5Tget_size(ft);
      if (n > 0 && n < (64u << 20)) {
        std::string buf(n, '\0');
        const hid_t mt = H5Tcopy(ft);
        if (H5Aread(a, mt, buf.data()) >= 0) out = buf.substr(0, std::strlen(buf.c_str()));
        H5Tclose(mt);
      }
    }
  }
  H5Tclose(ft);
  H5Aclose(a);
  return out;
}

// An extendible, chunked, compressed dataset of `cols` columns (0: 1-D).
hid_t make_dataset(hid_t file, const char* name, hid_t type, hsize_t cols) {
  const int rank = cols ? 2 : 1;
  const hsize_t dims[2] = {0, cols}, max[2] = {H5S_UNLIMITED, cols}, chunk[2] = {kChunkRows, cols ? cols : 1};
  const hid_t space = H5Screate_simple(rank, dims, max);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, rank, chunk);
  H5Pset_shuffle(dcpl);
  H5Pset_deflate(dcpl, kDeflateLevel);
  // A chunk cache that holds a whole chunk (4096 scans x every column): blocks
  // append to it in memory, and it is compressed once, not once per block.
  const hid_t dapl = H5Pcreate(H5P_DATASET_ACCESS);
  H5Pset_chunk_cache(dapl, 521, 64u << 20, 1.0);
  const hid_t d = H5Dcreate2(file, name, type, space, H5P_DEFAULT, dcpl, dapl);
  H5Pclose(dapl);
  H5Pclose(dcpl);
  H5Sclose(space);
  if (d < 0) throw std::runtime_error(std::string("HDF5: cannot create dataset ") + name);
  return d;
}

// Rows [at, at+rows) of the dataset, written from or read into `data`.
void rows_io(hid_t d, hid_t mem_type, hsize_t at, hsize_t rows, hsize_t cols, const void* in, void* out) {
  const int rank = cols ? 2 : 1;
  const hid_t fs = H5Dget_space(d);
  const hsize_t start[2] = {at, 0}, count[2] = {rows, cols};
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
  const hid_t ms = H5Screate_simple(rank, count, nullptr);
  const herr_t rc =
      in ? H5Dwrite(d, mem_type, ms, fs, H5P_DEFAULT, in) : H5Dread(d, mem_type, ms, fs, H5P_DEFAULT, out);
  H5Sclose(ms);
  H5Sclose(fs);
  if (rc < 0) throw std::runtime_error(in ? "HDF5: write failed" : "HDF5: read failed");
}

// Appends `rows` rows of `data` to the dataset.
void append(hid_t d, hid_t mem_type, hsize_t at, hsize_t rows, hsize_t cols, const void* data) {
  const hsize_t size[2] = {at + rows, cols};
  if (H5Dset_extent(d, size) < 0) throw std::runtime_error("HDF5: cannot extend a dataset");
  rows_io(d, mem_type, at, rows, cols, data, nullptr);
}

void read_rows(hid_t d, hid_t mem_type, hsize_t at, hsize_t rows, hsize_t cols, void* data) {
  rows_io(d, mem_type, at, rows, cols, nullptr, data);
}

}  // namespace sf::h5
