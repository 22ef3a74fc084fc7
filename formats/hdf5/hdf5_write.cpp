// SPDX-License-Identifier: Apache-2.0
// The HDF5 writer: datasets by channel group, chunked and compressed.
#include <strainflow/version.h>
#include <strainflow/hdf5_scans.hpp>

#include <strainflow/channel_roles.hpp>

#include <hdf5.h>
#include <libdeflate.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <stdexcept>

#include "hdf5_common.hpp"

namespace sf::h5 {

namespace {

// Chunks filtered here as HDF5's shuffle and deflate filters would filter
// them (the same bytes a reader's filters undo), then written whole with
// H5Dwrite_chunk: libdeflate's zlib stream is several times faster to make
// than zlib's, and a chunk is compressed once.
class ChunkPacker {
 public:
  ChunkPacker() : c_(libdeflate_alloc_compressor(kDeflateLevel)) {
    if (!c_) throw std::runtime_error("HDF5: libdeflate: cannot allocate a compressor");
  }
  ~ChunkPacker() { libdeflate_free_compressor(c_); }
  ChunkPacker(const ChunkPacker&) = delete;
  ChunkPacker& operator=(const ChunkPacker&) = delete;

  // Rows [row, row + rows) of a dataset of `cols` columns (0: 1-D) of
  // `esize`-byte elements; rows at most a chunk's, from a chunk boundary.
  void write(hid_t d, hsize_t row, hsize_t rows, hsize_t cols, size_t esize, const void* data) {
    const size_t width = cols ? cols : 1, n = kChunkRows * width, bytes = n * esize;
    const auto* in = static_cast<const unsigned char*>(data);
    if (rows < kChunkRows) {  // the last chunk: stored whole, the rest zeros past the extent
      full_.assign(bytes, 0);
      std::memcpy(full_.data(), data, rows * width * esize);
      in = full_.data();
    }
    // Shuffle: byte j of element i goes to j * n + i.
    shuffled_.resize(bytes);
    for (size_t i = 0; i < n; ++i)
      for (size_t j = 0; j < esize; ++j) shuffled_[j * n + i] = in[i * esize + j];
    packed_.resize(libdeflate_zlib_compress_bound(c_, bytes));
    const size_t size = libdeflate_zlib_compress(c_, shuffled_.data(), bytes, packed_.data(), packed_.size());
    if (size == 0) throw std::runtime_error("HDF5: libdeflate: a chunk did not compress into its bound");
    const hsize_t extent[2] = {row + rows, cols}, offset[2] = {row, 0};
    if (H5Dset_extent(d, extent) < 0) throw std::runtime_error("HDF5: cannot extend a dataset");
    if (H5Dwrite_chunk(d, H5P_DEFAULT, 0, offset, size, packed_.data()) < 0)
      throw std::runtime_error("HDF5: cannot write a chunk");
  }

 private:
  libdeflate_compressor* c_;
  std::vector<unsigned char> full_, shuffled_, packed_;
};

}  // namespace

struct Writer::Impl {
  std::string path;
  rec::Header h;
  hid_t file = -1, seq = -1, tns = -1, flags = -1;
  std::map<std::string, hid_t> sets;                // group -> dataset
  std::map<std::string, std::vector<size_t>> cols;  // group -> recording columns
  hsize_t rows = 0;
  // The scans not yet written: at most a chunk's.
  std::vector<uint64_t> p_seq;
  std::vector<int64_t> p_tns;
  std::vector<uint32_t> p_flags;
  std::map<std::string, std::vector<double>> pending;  // group -> rows x its columns
  ChunkPacker packer;
};

Writer::Writer(const std::string& path, const rec::Header& h) : impl_(std::make_unique<Impl>()) {
  static Quiet quiet;
  const uint16_t probe = 1;
  if (*reinterpret_cast<const unsigned char*>(&probe) != 1)  // chunks are packed from memory as the file's LE types
    throw std::runtime_error(path + ": HDF5 files are written little-endian; this host is not");
  Impl& m = *impl_;
  m.path = path;
  m.h = h;
  // The 1.8 file format or later: an attribute over 64 KiB (the channel
  // list of a wide board, a long robot file) goes to dense storage instead
  // of failing; every HDF5 since 2008 (h5py, MATLAB) reads it.
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  m.file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (m.file < 0) throw std::runtime_error("cannot create HDF5 file '" + path + "'");
  put_attr(m.file, "format", kFormat);
  put_attr(m.file, "strainflow_version", STRAINFLOW_VERSION_STRING);
  put_list_attr(m.file, "channels", h.channels);
  put_list_attr(m.file, "units", h.units);
  put_attr(m.file, "calibration", h.calibration);
  put_attr(m.file, "robot", h.robot);
  put_attr(m.file, "graph", h.graph);
  if (h.mono_to_epoch_ns != 0) put_attr(m.file, "mono_to_epoch_ns", rec::epoch_offset_text(h.mono_to_epoch_ns));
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
    put_list_attr(d, "channels", names);
    put_list_attr(d, "units", units);
    m.sets[g] = d;
    m.pending[g].reserve(kChunkRows * it->second.size());
  }
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
  }
}

// Scans are kept here until a whole chunk (kChunkRows) is in hand, then
// written at once: HDF5 then compresses each chunk once, from one write,
// not once per block with the chunk read back and extended.
void Writer::write(const rec::BlockData& b) {
  Impl& m = *impl_;
  if (m.file < 0) throw std::logic_error("HDF5 writer closed");
  for (uint32_t i = 0; i < b.n; ++i) {
    m.p_seq.push_back(b.seq[i]);
    m.p_tns.push_back(b.t_ns[i]);
    m.p_flags.push_back(b.flags[i]);
    const double* row = b.samples.data() + static_cast<size_t>(i) * b.channels;
    for (auto& [g, buf] : m.pending)
      for (const size_t c : m.cols[g]) buf.push_back(row[c]);
    if (m.p_seq.size() == kChunkRows) flush_rows();
  }
}

void Writer::flush_rows() {
  Impl& m = *impl_;
  const hsize_t n = m.p_seq.size();
  if (n == 0) return;
  // The file's types are the little-endian ones of this (little-endian) host.
  m.packer.write(m.seq, m.rows, n, 0, 8, m.p_seq.data());
  m.packer.write(m.tns, m.rows, n, 0, 8, m.p_tns.data());
  m.packer.write(m.flags, m.rows, n, 0, 4, m.p_flags.data());
  for (auto& [g, d] : m.sets) {
    auto& buf = m.pending[g];
    m.packer.write(d, m.rows, n, m.cols[g].size(), 8, buf.data());
    buf.clear();
  }
  m.p_seq.clear();
  m.p_tns.clear();
  m.p_flags.clear();
  m.rows += n;
}

void Writer::close() {
  Impl& m = *impl_;
  if (m.file < 0) return;
  flush_rows();
  for (auto& [g, d] : m.sets) H5Dclose(d);
  H5Dclose(m.seq);
  H5Dclose(m.tns);
  H5Dclose(m.flags);
  const herr_t rc = H5Fclose(m.file);
  m.file = -1;
  if (rc < 0) throw std::runtime_error("writing '" + m.path + "' failed");
}

}  // namespace sf::h5
