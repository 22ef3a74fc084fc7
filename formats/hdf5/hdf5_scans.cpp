// SPDX-License-Identifier: Apache-2.0
// The HDF5 reader: the parser (hdf5_parse.cpp) in a child process, its
// header and blocks through a pipe.
#include <strainflow/hdf5_scans.hpp>

#include <fcntl.h>
#include <hdf5.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "hdf5_common.hpp"
#include "hdf5_parse.hpp"

namespace sf::h5 {

bool Reader::is_hdf5(const std::string& path) {
  static Quiet quiet;
  return H5Fis_hdf5(path.c_str()) > 0;
}

// ---- the reader: HDF5 in a child process ------------------------------------
// libhdf5 itself is not safe on crafted files (fuzzing found a global-heap
// read that copies 2^60 bytes within 50 inputs). So the library runs in a
// child process of its own, which validates (hdf5_parse.cpp) and sends the header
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
    put_u64(h, static_cast<uint64_t>(p.h.mono_to_epoch_ns));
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
    m.h.mono_to_epoch_ns = static_cast<int64_t>(f.u64());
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
