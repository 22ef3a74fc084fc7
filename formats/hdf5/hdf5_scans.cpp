#include <strainflow/hdf5_scans.hpp>
#include <strainflow/version.h>

#include <hdf5.h>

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
  const herr_t rc = in ? H5Dwrite(d, mem_type, ms, fs, H5P_DEFAULT, in) : H5Dread(d, mem_type, ms, fs, H5P_DEFAULT, out);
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
  if ((starts(c, "l2_") || starts(c, "l3_")) &&
      (c.find("_s") == 2 || c.find("_rp_") == 2 || c.find("_rn_") == 2))
    return "strains";
  if (c == "yaw" || c == "shoulder" || c == "elbow" || c == "act_ab" || c == "act_de") return "joints";
  static const char* const est_prefix[] = {"p2_", "p3_", "p4_", "dp2_", "dp3_", "dp4_", "om_", "j2_", "j3_", "l2_", "l3_"};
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
      for (size_t k = 0; k < cols.size(); ++k) m.buf[i * cols.size() + k] = b.samples[static_cast<size_t>(i) * b.channels + cols[k]];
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

struct Reader::Impl {
  std::string path;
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
};

bool Reader::is_hdf5(const std::string& path) {
  static Quiet quiet;
  return H5Fis_hdf5(path.c_str()) > 0;
}

Reader::Reader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  static Quiet quiet;
  Impl& m = *impl_;
  m.path = path;
  m.file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (m.file < 0) throw std::runtime_error("cannot open '" + path + "' as HDF5");
  try {
    if (get_attr(m.file, "format") != kFormat)
      throw std::runtime_error(path + ": an HDF5 file, but not strainflow's (no attribute format = \"" + kFormat + "\")");
    m.h.channels = rec::split_list(get_attr(m.file, "channels"));
    m.h.units = rec::split_list(get_attr(m.file, "units"));
    m.h.calibration = get_attr(m.file, "calibration");
    m.h.robot = get_attr(m.file, "robot");
    m.h.graph = get_attr(m.file, "graph");
    auto open1 = [&](const char* name, hid_t& d) {
      d = H5Dopen2(m.file, name, H5P_DEFAULT);
      if (d < 0) throw std::runtime_error(path + ": no dataset " + name);
      const hid_t s = H5Dget_space(d);
      hsize_t dims[2] = {0, 0};
      const int rank = H5Sget_simple_extent_dims(s, dims, nullptr);
      H5Sclose(s);
      if (rank != 1) throw std::runtime_error(path + ": " + name + " is not one-dimensional");
      return dims[0];
    };
    m.rows = open1("/sequence", m.seq);
    if (open1("/acquisition_time_ns", m.tns) != m.rows || open1("/flags", m.flags) != m.rows)
      throw std::runtime_error(path + ": /sequence, /acquisition_time_ns and /flags differ in length");
    std::vector<bool> covered(m.h.channels.size(), false);
    for (const char* g : kGroups) {
      const std::string name = std::string("/") + g;
      if (H5Lexists(m.file, name.c_str(), H5P_DEFAULT) <= 0) continue;
      const hid_t d = H5Dopen2(m.file, name.c_str(), H5P_DEFAULT);
      const std::vector<std::string> names = rec::split_list(get_attr(d, "channels"));
      const hid_t s = H5Dget_space(d);
      hsize_t dims[2] = {0, 0};
      const int rank = H5Sget_simple_extent_dims(s, dims, nullptr);
      H5Sclose(s);
      m.sets.emplace_back(d, std::vector<size_t>{});
      if (rank != 2 || dims[0] != m.rows || dims[1] != names.size())
        throw std::runtime_error(path + ": " + name + " is not " + std::to_string(m.rows) + " x " +
                                 std::to_string(names.size()) + " (its channels attribute)");
      for (const auto& n : names) {
        size_t k = 0;
        while (k < m.h.channels.size() && m.h.channels[k] != n) ++k;
        if (k == m.h.channels.size() || covered[k])
          throw std::runtime_error(path + ": " + name + " has channel '" + n + "', not in the file's channels or twice");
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

Reader::~Reader() { impl_->close(); }
const rec::Header& Reader::header() const { return impl_->h; }
uint64_t Reader::offset() const { return impl_->at; }
uint64_t Reader::size() const { return impl_->rows; }

rec::ReadStatus Reader::next(rec::BlockData& out) {
  Impl& m = *impl_;
  if (m.at >= m.rows) return rec::ReadStatus::kEnd;
  const hsize_t n = std::min<hsize_t>(kChunkRows, m.rows - m.at);
  out.n = static_cast<uint32_t>(n);
  out.channels = static_cast<uint32_t>(m.h.channels.size());
  out.seq.resize(n);
  out.t_ns.resize(n);
  out.flags.resize(n);
  out.samples.assign(n * out.channels, 0.0);
  read_rows(m.seq, H5T_NATIVE_UINT64, m.at, n, 0, out.seq.data());
  read_rows(m.tns, H5T_NATIVE_INT64, m.at, n, 0, out.t_ns.data());
  read_rows(m.flags, H5T_NATIVE_UINT32, m.at, n, 0, out.flags.data());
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
