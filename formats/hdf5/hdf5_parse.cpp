// SPDX-License-Identifier: Apache-2.0
#include "hdf5_parse.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <unordered_map>

#include "hdf5_common.hpp"

namespace sf::h5 {

// ---- reader ----------------------------------------------------------------
// A .h5 is hostile input: every dataset the reader opens is a hard link in
// the file itself, of the rank and shape it must have, with its data in the
// file (no external storage, no virtual dataset, no filter but deflate,
// shuffle and fletcher32, no filter plugin ever loaded), claiming no more
// than the file can hold; sequence numbers, times and flags are converted
// with every HDF5 conversion exception an error, never clamped.

namespace {

// deflate's best case is about 1032:1; no file of ours comes near it.
constexpr double kMaxInflate = 1100.0;

// The conversion exception a read met (HDF5's callback), for the message.
struct ConvCheck {
  H5T_conv_except_t what{};
  bool hit = false;
};

H5T_conv_ret_t refuse_conversion(H5T_conv_except_t e, hid_t, hid_t, void*, void*, void* user) {
  auto* c = static_cast<ConvCheck*>(user);
  if (!c->hit) c->what = e, c->hit = true;
  return H5T_CONV_ABORT;
}

const char* conversion_text(H5T_conv_except_t e) {
  switch (e) {
    case H5T_CONV_EXCEPT_RANGE_HI:
      return "a value above the type's range";
    case H5T_CONV_EXCEPT_RANGE_LOW:
      return "a value below the type's range (negative?)";
    case H5T_CONV_EXCEPT_TRUNCATE:
      return "a value that is not a whole number (a fraction or NaN)";
    case H5T_CONV_EXCEPT_PRECISION:
      return "a value that loses precision";
    case H5T_CONV_EXCEPT_PINF:
      return "+infinity";
    case H5T_CONV_EXCEPT_NINF:
      return "-infinity";
    case H5T_CONV_EXCEPT_NAN:
      return "NaN";
  }
  return "a value out of range";
}

struct Plist {
  hid_t id;
  explicit Plist(hid_t i) : id(i) {}
  ~Plist() {
    if (id >= 0) H5Pclose(id);
  }
};

}  // namespace

std::vector<std::string> Parser::list_attr(hid_t obj, const char* attr, const std::string& where) const {
  try {
    return get_list_attr(obj, attr);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + where + ": " + e.what());
  }
}

hid_t Parser::open_checked(const std::string& name, int rank, hsize_t dims[2], bool required) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) {
    if (required) refuse("", "has no dataset " + name);
    return -1;
  }
  H5L_info_t li{};
  if (H5Lget_info(file, name.c_str(), &li, H5P_DEFAULT) < 0) refuse(name, "cannot be read (its link is damaged)");
  if (li.type != H5L_TYPE_HARD)
    refuse(name, li.type == H5L_TYPE_EXTERNAL ? "is an external link (to another file): refused"
                                              : "is a soft or user-defined link, not a dataset of its own: refused");
  H5O_info_t oi{};
  if (H5Oget_info_by_name(file, name.c_str(), &oi, H5P_DEFAULT) < 0 || oi.type != H5O_TYPE_DATASET)
    refuse(name, "is not a dataset");
  const hid_t d = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (d < 0) refuse(name, "cannot be opened as a dataset");
  try {
    const Plist dcpl(H5Dget_create_plist(d));
    if (dcpl.id < 0) refuse(name, "has no readable creation properties");
    if (H5Pget_external_count(dcpl.id) != 0) refuse(name, "keeps its data in external files: refused");
    const H5D_layout_t layout = H5Pget_layout(dcpl.id);
    if (layout == H5D_VIRTUAL) refuse(name, "is a virtual dataset (its data is in other files): refused");
    if (layout != H5D_CHUNKED && layout != H5D_CONTIGUOUS && layout != H5D_COMPACT)
      refuse(name, "has an unknown layout");
    bool inflates = false;
    const int nf = H5Pget_nfilters(dcpl.id);
    if (nf < 0) refuse(name, "has an unreadable filter pipeline");
    for (int i = 0; i < nf; ++i) {
      unsigned fl = 0, cfg = 0;
      size_t nelem = 0;
      char fname[64] = {};
      const H5Z_filter_t f =
          H5Pget_filter2(dcpl.id, static_cast<unsigned>(i), &fl, &nelem, nullptr, sizeof fname, fname, &cfg);
      if (f == H5Z_FILTER_DEFLATE)
        inflates = true;
      else if (f != H5Z_FILTER_SHUFFLE && f != H5Z_FILTER_FLETCHER32)
        refuse(name, "uses HDF5 filter " + std::to_string(f) + " ('" +
                         std::string(fname, strnlen(fname, sizeof fname)) +
                         "'); strainflow reads deflate, shuffle and fletcher32 only");
    }
    const hid_t space = H5Dget_space(d);
    const int got = space < 0 ? -1 : H5Sget_simple_extent_ndims(space);
    if (got != rank) {
      if (space >= 0) H5Sclose(space);
      refuse(name, "has " + std::to_string(got) + " dimensions, not " + std::to_string(rank));
    }
    dims[0] = dims[1] = 1;
    H5Sget_simple_extent_dims(space, dims, nullptr);
    H5Sclose(space);
    const hid_t type = H5Dget_type(d);
    const H5T_class_t cls = H5Tget_class(type);
    const size_t elem = H5Tget_size(type);
    H5Tclose(type);
    if ((cls != H5T_INTEGER && cls != H5T_FLOAT) || elem == 0 || elem > 16)
      refuse(name, "does not hold numbers (HDF5 type class " + std::to_string(static_cast<int>(cls)) + ")");
    // What it claims against what the file can hold.
    const double claimed = static_cast<double>(dims[0]) * static_cast<double>(dims[1]) * static_cast<double>(elem);
    const double stored = static_cast<double>(H5Dget_storage_size(d));
    const std::string claim =
        "claims " + std::to_string(dims[0]) + (rank == 2 ? " x " + std::to_string(dims[1]) : "") + " values";
    if (stored > static_cast<double>(file_bytes))
      refuse(name, "claims more storage than the file's " + std::to_string(file_bytes) + " bytes");
    if (claimed > 0 && claimed > stored * (inflates ? kMaxInflate : 1.0))
      refuse(name, claim + " but stores " + std::to_string(static_cast<uint64_t>(stored)) +
                       " bytes: the file cannot hold them (a damaged or crafted size)");
    if (layout == H5D_CONTIGUOUS && claimed > 0) {
      const haddr_t off = H5Dget_offset(d);
      if (off == HADDR_UNDEF || static_cast<double>(off) + stored > static_cast<double>(file_bytes))
        refuse(name, claim + " stored past the end of the file");
    }
    if (layout == H5D_CHUNKED && claimed > 0) {
      hsize_t chunk[2] = {1, 1}, have = 0;
      if (H5Pget_chunk(dcpl.id, rank, chunk) != rank || chunk[0] == 0 || chunk[1] == 0)
        refuse(name, "has no valid chunk shape");
      hsize_t need = (dims[0] + chunk[0] - 1) / chunk[0];
      if (rank == 2) need *= (dims[1] + chunk[1] - 1) / chunk[1];
      const hid_t fs = H5Dget_space(d);  // (1.10 takes no H5S_ALL here)
      const herr_t rc = fs < 0 ? -1 : H5Dget_num_chunks(d, fs, &have);
      if (fs >= 0) H5Sclose(fs);
      if (rc < 0 || have < need)
        refuse(name,
               claim + " but holds " + std::to_string(have) + " of the " + std::to_string(need) + " chunks they need");
    }
  } catch (...) {
    H5Dclose(d);
    throw;
  }
  return d;
}

void Parser::read_exact(hid_t d, const char* name, hid_t mem_type, hsize_t n, void* out) {
  ConvCheck check;
  const Plist dxpl(H5Pcreate(H5P_DATASET_XFER));
  H5Pset_type_conv_cb(dxpl.id, refuse_conversion, &check);
  const hid_t fs = H5Dget_space(d);
  const hsize_t start[1] = {at}, count[1] = {n};
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
  const hid_t ms = H5Screate_simple(1, count, nullptr);
  const herr_t rc = H5Dread(d, mem_type, ms, fs, dxpl.id, out);
  H5Sclose(ms);
  H5Sclose(fs);
  if (check.hit)
    refuse(name, std::string("rows ") + std::to_string(at) + ".." + std::to_string(at + n - 1) + ": " +
                     conversion_text(check.what) + ": refused, not clamped");
  if (rc < 0)
    refuse(name, "rows " + std::to_string(at) + ".." + std::to_string(at + n - 1) + ": read failed (damaged?)");
}

Parser::Parser(const std::string& p) {
  static Quiet quiet;
  // No filter plugin is ever loaded on a file's say-so (HDF5_PLUGIN_PATH).
  static const bool no_plugins = H5PLset_loading_state(0) >= 0;
  (void)no_plugins;
  Parser& m = *this;
  m.path = p;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode))
    throw std::runtime_error("'" + path + "' is not a regular file");
  m.file_bytes = static_cast<uint64_t>(st.st_size);
  m.file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (m.file < 0) throw std::runtime_error("cannot open '" + path + "' as HDF5");
  try {
    if (get_attr(m.file, "format") != kFormat)
      throw std::runtime_error(path + ": an HDF5 file, but not strainflow's (no attribute format = \"" + kFormat +
                               "\")");
    m.h.channels = list_attr(m.file, "channels", "the file");
    m.h.units = list_attr(m.file, "units", "the file");
    m.h.calibration = get_attr(m.file, "calibration");
    m.h.robot = get_attr(m.file, "robot");
    m.h.graph = get_attr(m.file, "graph");
    if (const std::string e = get_attr(m.file, "mono_to_epoch_ns");
        !e.empty() && !rec::parse_epoch_offset(e, m.h.mono_to_epoch_ns))
      throw std::runtime_error(path + ": its attribute mono_to_epoch_ns '" + e.substr(0, 40) +
                               "' is not a whole number of ns");
    hsize_t dims[2];
    m.seq = m.open_checked("/sequence", 1, dims, true);
    m.rows = dims[0];
    m.tns = m.open_checked("/acquisition_time_ns", 1, dims, true);
    const hsize_t t_rows = dims[0];
    m.flags = m.open_checked("/flags", 1, dims, true);
    if (t_rows != m.rows || dims[0] != m.rows)
      throw std::runtime_error(path + ": /sequence, /acquisition_time_ns and /flags differ in length");
    std::vector<bool> covered(m.h.channels.size(), false);
    // Each channel's column by its name, once (a file of 200,000 channels
    // was matched name by name against every other, quadratically).
    std::unordered_map<std::string_view, size_t> column;
    column.reserve(m.h.channels.size());
    for (size_t k = 0; k < m.h.channels.size(); ++k) column.emplace(m.h.channels[k], k);
    for (const char* g : kGroups) {
      const std::string name = std::string("/") + g;
      const hid_t d = m.open_checked(name, 2, dims, false);
      if (d < 0) continue;
      m.sets.emplace_back(d, std::vector<size_t>{});
      const std::vector<std::string> names = list_attr(d, "channels", name);
      if (dims[0] != m.rows || dims[1] != names.size())
        throw std::runtime_error(path + ": " + name + " is not " + std::to_string(m.rows) + " x " +
                                 std::to_string(names.size()) + " (its channels attribute)");
      for (const auto& n : names) {
        const auto at = column.find(n);
        const size_t k = at == column.end() ? m.h.channels.size() : at->second;
        if (k == m.h.channels.size() || covered[k])
          throw std::runtime_error(path + ": " + name + " has channel '" + n +
                                   "', not in the file's channels or twice");
        covered[k] = true;
        m.sets.back().second.push_back(k);
      }
    }
    for (size_t k = 0; k < covered.size(); ++k)
      if (!covered[k]) throw std::runtime_error(path + ": channel '" + m.h.channels[k] + "' is in no dataset");
  } catch (...) {
    m.close();
    throw;
  }
}

rec::ReadStatus Parser::next(rec::BlockData& out) {
  Parser& m = *this;
  if (m.at >= m.rows) return rec::ReadStatus::kEnd;
  const hsize_t n = std::min<hsize_t>(kChunkRows, m.rows - m.at);
  out.n = static_cast<uint32_t>(n);
  out.channels = static_cast<uint32_t>(m.h.channels.size());
  out.seq.resize(n);
  out.t_ns.resize(n);
  out.flags.resize(n);
  out.samples.assign(n * out.channels, 0.0);
  m.read_exact(m.seq, "/sequence", H5T_NATIVE_UINT64, n, out.seq.data());
  m.read_exact(m.tns, "/acquisition_time_ns", H5T_NATIVE_INT64, n, out.t_ns.data());
  m.read_exact(m.flags, "/flags", H5T_NATIVE_UINT32, n, out.flags.data());
  for (const auto& [d, cols] : m.sets) {
    m.buf.resize(n * cols.size());
    read_rows(d, H5T_NATIVE_DOUBLE, m.at, n, cols.size(), m.buf.data());
    for (hsize_t i = 0; i < n; ++i)
      for (size_t k = 0; k < cols.size(); ++k) out.samples[i * out.channels + cols[k]] = m.buf[i * cols.size() + k];
  }
  m.at += n;
  return rec::ReadStatus::kBlock;
}

}  // namespace sf::h5
