// SPDX-License-Identifier: Apache-2.0
#include <strainflow/version.h>
#include <strainflow/hdf5_scans.hpp>

#include <fcntl.h>
#include <hdf5.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <map>
#include <stdexcept>

namespace sf::h5 {

namespace {

constexpr hsize_t kChunkRows = 4096;
constexpr const char* kFormat = "strainflow-hdf5 1";
const char* const kGroups[] = {"time", "strains", "joints", "estimates", "other"};

bool starts(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }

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
  H5Pset_deflate(dcpl, 4);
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

// Silences HDF5's own error stack printing while we report by exception.
struct Quiet {
  Quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};

}  // namespace

std::string group_of(const std::string& c) {
  if (c == "t") return "time";
  if ((starts(c, "l2_") || starts(c, "l3_")) && (c.find("_s") == 2 || c.find("_rp_") == 2 || c.find("_rn_") == 2))
    return "strains";
  if (c == "yaw" || c == "shoulder" || c == "elbow" || c == "act_ab" || c == "act_de") return "joints";
  static const char* const est_prefix[] = {"p2_", "p3_", "p4_", "dp2_", "dp3_", "dp4_",
                                           "om_", "j2_", "j3_", "l2_",  "l3_"};
  static const char* const est_exact[] = {"x", "y", "z", "dx", "dy", "dz", "rx", "ry", "rz"};
  for (const char* e : est_exact)
    if (c == e) return "estimates";
  for (const char* p : est_prefix)
    if (starts(c, p)) return "estimates";
  return "other";
}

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
  for (size_t c = 0; c < h.channels.size(); ++c) m.cols[group_of(h.channels[c])].push_back(c);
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
  // Rows [at, at + n) of a 1-D dataset, every conversion exception an error.
  void read_exact(hid_t d, const char* name, hid_t mem_type, hsize_t n, void* out);
};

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

bool Reader::is_hdf5(const std::string& path) {
  static Quiet quiet;
  return H5Fis_hdf5(path.c_str()) > 0;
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
    m.h.channels = rec::split_list(get_attr(m.file, "channels"));
    m.h.units = rec::split_list(get_attr(m.file, "units"));
    m.h.calibration = get_attr(m.file, "calibration");
    m.h.robot = get_attr(m.file, "robot");
    m.h.graph = get_attr(m.file, "graph");
    hsize_t dims[2];
    m.seq = m.open_checked("/sequence", 1, dims, true);
    m.rows = dims[0];
    m.tns = m.open_checked("/acquisition_time_ns", 1, dims, true);
    const hsize_t t_rows = dims[0];
    m.flags = m.open_checked("/flags", 1, dims, true);
    if (t_rows != m.rows || dims[0] != m.rows)
      throw std::runtime_error(path + ": /sequence, /acquisition_time_ns and /flags differ in length");
    std::vector<bool> covered(m.h.channels.size(), false);
    for (const char* g : kGroups) {
      const std::string name = std::string("/") + g;
      const hid_t d = m.open_checked(name, 2, dims, false);
      if (d < 0) continue;
      m.sets.emplace_back(d, std::vector<size_t>{});
      const std::vector<std::string> names = rec::split_list(get_attr(d, "channels"));
      if (dims[0] != m.rows || dims[1] != names.size())
        throw std::runtime_error(path + ": " + name + " is not " + std::to_string(m.rows) + " x " +
                                 std::to_string(names.size()) + " (its channels attribute)");
      for (const auto& n : names) {
        size_t k = 0;
        while (k < m.h.channels.size() && m.h.channels[k] != n) ++k;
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

// ---- the reader: HDF5 in a child process ------------------------------------
// libhdf5 itself is not safe on crafted files (fuzzing found a global-heap
// read that copies 2^60 bytes within 50 inputs). So the library runs in a
// child process of its own, which validates as above and sends the header
// and the blocks through a pipe; a child killed by a signal (or by the
// sanitizers) is a refused file, never a crash of the reader's process.
//   frame = u8 type ('H' header, 'B' block, 'Z' end, 'E' error), u64 size, payload

namespace {

constexpr uint64_t kMaxFrame = uint64_t{1} << 30;

void put_u32(std::string& b, uint32_t v) { b.append(reinterpret_cast<const char*>(&v), 4); }
void put_u64(std::string& b, uint64_t v) { b.append(reinterpret_cast<const char*>(&v), 8); }
void put_text(std::string& b, const std::string& s) {
  put_u64(b, s.size());
  b += s;
}
void put_list(std::string& b, const std::vector<std::string>& v) {
  put_u64(b, v.size());
  for (const auto& s : v) put_text(b, s);
}

bool write_all(int fd, const char* p, size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

bool send(int fd, char type, const std::string& payload) {
  std::string h(1, type);
  put_u64(h, payload.size());
  return write_all(fd, h.data(), h.size()) && write_all(fd, payload.data(), payload.size());
}

// In the child: the whole file through the pipe, or the refusal.
[[noreturn]] void serve(const std::string& path, int fd) {
  try {
    Parser p(path);
    std::string h;
    put_u64(h, p.rows);
    put_list(h, p.h.channels);
    put_list(h, p.h.units);
    put_text(h, p.h.calibration);
    put_text(h, p.h.robot);
    put_text(h, p.h.graph);
    if (!send(fd, 'H', h)) ::_exit(0);
    rec::BlockData b;
    std::string out;
    while (p.next(b) == rec::ReadStatus::kBlock) {
      out.clear();
      put_u32(out, b.n);
      put_u32(out, b.channels);
      out.append(reinterpret_cast<const char*>(b.seq.data()), 8 * size_t{b.n});
      out.append(reinterpret_cast<const char*>(b.t_ns.data()), 8 * size_t{b.n});
      out.append(reinterpret_cast<const char*>(b.flags.data()), 4 * size_t{b.n});
      out.append(reinterpret_cast<const char*>(b.samples.data()), 8 * b.samples.size());
      if (!send(fd, 'B', out)) ::_exit(0);
    }
    send(fd, 'Z', "");
  } catch (const std::exception& e) {
    send(fd, 'E', e.what());
  } catch (...) {
    send(fd, 'E', path + ": the HDF5 reader failed");
  }
  ::_exit(0);
}

// Bounds-checked reads from a frame.
struct Frame {
  std::string data;
  size_t at = 0;
  bool ok = true;
  bool take(void* out, size_t n) {
    if (!ok || data.size() - at < n) return ok = false;
    std::memcpy(out, data.data() + at, n);
    at += n;
    return true;
  }
  uint64_t u64() {
    uint64_t v = 0;
    take(&v, 8);
    return v;
  }
  uint32_t u32() {
    uint32_t v = 0;
    take(&v, 4);
    return v;
  }
  std::string text() {
    const uint64_t n = u64();
    if (!ok || n > data.size() - at) return ok = false, std::string();
    std::string s = data.substr(at, n);
    at += n;
    return s;
  }
  std::vector<std::string> list() {
    const uint64_t n = u64();
    std::vector<std::string> v;
    for (uint64_t i = 0; ok && i < n && i <= data.size(); ++i) v.push_back(text());
    return v;
  }
};

}  // namespace

struct Reader::Impl {
  std::string path;
  int timeout_ms = 0;
  pid_t pid = -1;
  int fd = -1;
  rec::Header h;
  uint64_t rows = 0, at = 0;
  bool ended = false;

  // The next frame; on a pipe that ends early, the child's fate as the error.
  char frame(Frame& f) {
    unsigned char head[9];
    if (!read_all(head, 9)) failed_child();
    uint64_t n;
    std::memcpy(&n, head + 1, 8);
    if (n > kMaxFrame)
      throw std::runtime_error(path + ": the HDF5 reader sent a frame of " + std::to_string(n) + " bytes");
    f.data.resize(n);
    f.at = 0;
    f.ok = true;
    if (!read_all(f.data.data(), n)) failed_child();
    return static_cast<char>(head[0]);
  }
  bool read_all(void* out, size_t n) {
    auto* p = static_cast<char*>(out);
    while (n > 0) {
      // A library stuck in a loop on a crafted file: no frame for a minute.
      pollfd pf{fd, POLLIN, 0};
      const int ready = ::poll(&pf, 1, timeout_ms);
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) {
        ::kill(pid, SIGKILL);
        reap();
        throw std::runtime_error(path + ": the HDF5 library sent nothing for " + std::to_string(timeout_ms / 1000.0) +
                                 " s reading it after " + std::to_string(at) +
                                 " rows (stuck on a damaged or crafted "
                                 "file): refused");
      }
      const ssize_t r = ::read(fd, p, n);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) return false;
      p += r;
      n -= static_cast<size_t>(r);
    }
    return true;
  }
  int reap() {
    int st = 0;
    if (pid > 0) {
      while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
      }
      pid = -1;
    }
    return st;
  }
  [[noreturn]] void failed_child() {
    const int st = reap();
    const std::string how =
        WIFSIGNALED(st) ? "was killed by signal " + std::to_string(WTERMSIG(st)) + " (" + strsignal(WTERMSIG(st)) + ")"
                        : "ended early (exit " + std::to_string(WEXITSTATUS(st)) + ")";
    throw std::runtime_error(path + ": the HDF5 library " + how + " reading it after " + std::to_string(at) +
                             " rows: a damaged or crafted file, refused");
  }
  void close() {
    if (fd >= 0) ::close(fd), fd = -1;
    if (pid > 0) ::kill(pid, SIGKILL);
    reap();
  }
};

Reader::Reader(const std::string& path, int timeout_ms) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.timeout_ms = timeout_ms;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(path + ": cannot make a pipe: " + std::strerror(errno));
  m.pid = ::fork();
  if (m.pid < 0) {
    const int e = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    throw std::runtime_error(path + ": cannot start the HDF5 reader: " + std::strerror(e));
  }
  if (m.pid == 0) {
    ::close(fds[0]);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    // What the library says as it fails is the parent's to report, once.
    if (const int null = ::open("/dev/null", O_WRONLY); null >= 0) ::dup2(null, 2);
    serve(path, fds[1]);
  }
  ::close(fds[1]);
  m.fd = fds[0];
  try {
    Frame f;
    const char type = m.frame(f);
    if (type == 'E') throw std::runtime_error(f.data);
    if (type != 'H') throw std::runtime_error(path + ": the HDF5 reader sent no header");
    m.rows = f.u64();
    m.h.channels = f.list();
    m.h.units = f.list();
    m.h.calibration = f.text();
    m.h.robot = f.text();
    m.h.graph = f.text();
    if (!f.ok) throw std::runtime_error(path + ": the HDF5 reader sent a header that does not parse");
  } catch (...) {
    m.close();
    throw;
  }
}

Reader::~Reader() { impl_->close(); }
const rec::Header& Reader::header() const { return impl_->h; }
uint64_t Reader::offset() const { return impl_->at; }
uint64_t Reader::size() const { return impl_->rows; }

rec::ReadStatus Reader::next(rec::BlockData& out) {
  Impl& m = *impl_;
  if (m.ended) return rec::ReadStatus::kEnd;
  Frame f;
  const char type = m.frame(f);
  if (type == 'E') throw std::runtime_error(f.data);
  if (type == 'Z') {
    m.ended = true;
    m.reap();
    if (m.at != m.rows)
      throw std::runtime_error(m.path + ": the HDF5 reader ended after " + std::to_string(m.at) + " of " +
                               std::to_string(m.rows) + " rows");
    return rec::ReadStatus::kEnd;
  }
  const uint32_t n = f.u32(), c = f.u32();
  if (type != 'B' || !f.ok || c != m.h.channels.size() || n == 0 || n > kChunkRows ||
      f.data.size() != 8 + size_t{n} * (20 + 8 * size_t{c}))
    throw std::runtime_error(m.path + ": the HDF5 reader sent a block that does not parse");
  out.n = n;
  out.channels = c;
  out.seq.resize(n);
  out.t_ns.resize(n);
  out.flags.resize(n);
  out.samples.resize(size_t{n} * c);
  f.take(out.seq.data(), 8 * size_t{n});
  f.take(out.t_ns.data(), 8 * size_t{n});
  f.take(out.flags.data(), 4 * size_t{n});
  f.take(out.samples.data(), 8 * out.samples.size());
  m.at += n;
  return rec::ReadStatus::kBlock;
}

}  // namespace sf::h5
