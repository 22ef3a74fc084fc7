// SPDX-License-Identifier: Apache-2.0
// The HDF5 writer: datasets by channel group, chunked and compressed.
#include <strainflow/version.h>
#include <strainflow/hdf5_scans.hpp>

#include <strainflow/channel_roles.hpp>

#include <hdf5.h>

#include <map>
#include <stdexcept>

#include "hdf5_common.hpp"

namespace sf::h5 {

struct Writer::Impl {
  std::string path;
  rec::Header h;
  hid_t file = -1, seq = -1, tns = -1, flags = -1;
  std::map<std::string, hid_t> sets;                // group -> dataset
  std::map<std::string, std::vector<size_t>> cols;  // group -> recording columns
  hsize_t rows = 0;
  std::vector<double> buf;
};

Writer::Writer(const std::string& path, const rec::Header& h) : impl_(std::make_unique<Impl>()) {
  static Quiet quiet;
  Impl& m = *impl_;
  m.path = path;
  m.h = h;
  m.file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (m.file < 0) throw std::runtime_error("cannot create HDF5 file '" + path + "'");
  put_attr(m.file, "format", kFormat);
  put_attr(m.file, "strainflow_version", STRAINFLOW_VERSION_STRING);
  put_attr(m.file, "channels", rec::join_list(h.channels));
  put_attr(m.file, "units", rec::join_list(h.units));
  put_attr(m.file, "calibration", h.calibration);
  put_attr(m.file, "robot", h.robot);
  put_attr(m.file, "graph", h.graph);
  m.seq = make_dataset(m.file, "/sequence", H5T_STD_U64LE, 0);
  m.tns = make_dataset(m.file, "/acquisition_time_ns", H5T_STD_I64LE, 0);
  m.flags = make_dataset(m.file, "/flags", H5T_STD_U32LE, 0);
  for (size_t c = 0; c < h.channels.size(); ++c)
    m.cols[channels::group_of(h.channels[c], c < h.units.size() ? h.units[c] : "")].push_back(c);
  for (const char* g : kGroups) {
    auto it = m.cols.find(g);
    if (it == m.cols.end()) continue;
    const hid_t d = make_dataset(m.file, (std::string("/") + g).c_str(), H5T_IEEE_F64LE, it->second.size());
    std::vector<std::string> names, units;
    for (size_t c : it->second) {
      names.push_back(h.channels[c]);
      units.push_back(c < h.units.size() ? h.units[c] : "");
    }
    put_attr(d, "channels", rec::join_list(names));
    put_attr(d, "units", rec::join_list(units));
    m.sets[g] = d;
  }
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
  }
}

void Writer::write(const rec::BlockData& b) {
  Impl& m = *impl_;
  if (m.file < 0) throw std::logic_error("HDF5 writer closed");
  if (b.n == 0) return;
  append(m.seq, H5T_NATIVE_UINT64, m.rows, b.n, 0, b.seq.data());
  append(m.tns, H5T_NATIVE_INT64, m.rows, b.n, 0, b.t_ns.data());
  append(m.flags, H5T_NATIVE_UINT32, m.rows, b.n, 0, b.flags.data());
  for (const auto& [g, d] : m.sets) {
    const auto& cols = m.cols[g];
    m.buf.resize(static_cast<size_t>(b.n) * cols.size());
    for (uint32_t i = 0; i < b.n; ++i)
      for (size_t k = 0; k < cols.size(); ++k)
        m.buf[i * cols.size() + k] = b.samples[static_cast<size_t>(i) * b.channels + cols[k]];
    append(d, H5T_NATIVE_DOUBLE, m.rows, b.n, cols.size(), m.buf.data());
  }
  m.rows += b.n;
}

void Writer::close() {
  Impl& m = *impl_;
  if (m.file < 0) return;
  for (auto& [g, d] : m.sets) H5Dclose(d);
  H5Dclose(m.seq);
  H5Dclose(m.tns);
  H5Dclose(m.flags);
  const herr_t rc = H5Fclose(m.file);
  m.file = -1;
  if (rc < 0) throw std::runtime_error("writing '" + m.path + "' failed");
}

}  // namespace sf::h5
