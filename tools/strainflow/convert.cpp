// strainflow convert: a recording (.sfrec) to a Scan CSV and back.
#include "convert.hpp"

#include <strainflow/recording.hpp>
#include <strainflow/scan_csv.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "files.hpp"

namespace sf {

namespace {

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

// Returns the number of scans written.
uint64_t rec_to_csv(const std::string& in, const std::string& out, bool salvage) {
  rec::Reader r(in, salvage);
  std::FILE* f = std::fopen(out.c_str(), "w");
  if (!f) throw std::runtime_error("cannot create '" + out + "': " + std::strerror(errno));
  std::string line = "seq";
  for (const auto& c : r.header().channels) line += "," + c;
  std::fprintf(f, "%s\n", line.c_str());
  rec::BlockData b;
  uint64_t scans = 0;
  char buf[64];
  rec::Reader::Status st;
  try {
    while ((st = r.next(b)) == rec::Reader::Status::kBlock) {
      for (uint32_t i = 0; i < b.n; ++i) {
        line.assign(buf, std::to_chars(buf, buf + sizeof buf, b.seq[i]).ptr);
        for (uint32_t c = 0; c < b.channels; ++c) {
          line += ',';
          line.append(buf, std::to_chars(buf, buf + sizeof buf, b.samples[static_cast<size_t>(i) * b.channels + c]).ptr);
        }
        line += '\n';
        std::fputs(line.c_str(), f);
      }
      scans += b.n;
    }
  } catch (...) {
    std::fclose(f);
    throw;
  }
  if (std::fclose(f) != 0) throw std::runtime_error("writing '" + out + "' failed: " + std::strerror(errno));
  for (const auto& d : r.damage()) std::fprintf(stderr, "strainflow convert: %s\n", d.c_str());
  if (!r.damage().empty())
    std::fprintf(stderr, "strainflow convert: salvaged: %llu scans lost in %zu damaged stretches\n",
                 static_cast<unsigned long long>(r.lost_scans()), r.damage().size());
  if (st == rec::Reader::Status::kTruncated) std::fprintf(stderr, "strainflow convert: %s\n", r.truncation().c_str());
  return scans;
}

// A seq cell, or throws naming the row.
uint64_t parse_seq(const char*& p, const char* end, const std::string& where) {
  uint64_t v = 0;
  const char* next = scan_csv::parse_seq(p, end, v);
  if (!next)
    throw std::runtime_error(where + ": seq: expected a whole number >= 0, found '" +
                             std::string(p, static_cast<size_t>(std::find(p, end, ',') - p)) + "'");
  p = next;
  return v;
}

uint64_t csv_to_rec(const std::string& in, const std::string& out) {
  std::ifstream f(in);
  if (!f) throw std::runtime_error("cannot open '" + in + "'");
  std::string line;
  if (!std::getline(f, line)) throw std::runtime_error(in + ": empty (expected a header row)");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  scan_csv::strip_bom(line);
  rec::Header h;
  int seq_col = -1, col = 0;
  std::stringstream hs(line);
  for (std::string name; std::getline(hs, name, ','); ++col) {
    if (name == "seq") {
      seq_col = col;
      continue;
    }
    h.channels.push_back(name);
    h.units.push_back(rec::unit_of(name));
  }
  h.calibration = "converted from " + in;
  rec::Writer w(out, h, 1.0);
  rec::BlockData b;
  b.channels = static_cast<uint32_t>(h.channels.size());
  uint64_t scans = 0, line_no = 1;
  auto flush = [&] {
    if (!b.n) return;
    const std::string e = w.write(b);
    if (!e.empty()) throw std::runtime_error(e);
    b.n = 0;
    b.seq.clear(), b.t_ns.clear(), b.flags.clear(), b.samples.clear();
  };
  while (std::getline(f, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::string where = in + ":" + std::to_string(line_no);
    const char* p = line.c_str();
    const char* end = p + line.size();
    uint64_t seq = scans;
    for (int c = 0; c < col; ++c) {
      if (c == seq_col) {
        seq = parse_seq(p, end, where);
      } else {
        double v = 0;
        const auto r = std::from_chars(p, end, v);
        if (r.ec != std::errc())
          throw std::runtime_error(where + ": column " + std::to_string(c + 1) + ": not a number");
        b.samples.push_back(v);
        p = r.ptr;
      }
      if (c + 1 < col) {
        if (p == end || *p != ',') throw std::runtime_error(where + ": expected " + std::to_string(col) + " columns");
        ++p;
      } else if (p != end) {
        // A value beyond the header's columns would be dropped unseen.
        throw std::runtime_error(where + ": more values than the header's " + std::to_string(col) + " columns");
      }
    }
    b.seq.push_back(seq);
    b.t_ns.push_back(0);  // a Scan CSV has no acquisition times
    b.flags.push_back(0);
    ++b.n;
    ++scans;
    if (b.n == 1024) flush();
  }
  flush();
  return scans;
}

// Whether `out` is `in` itself: the same file by another name, a hard link
// or a symlink to it. Writing it would destroy the input.
bool same_file(const std::string& in, const std::string& out) {
  struct stat a {}, b {};
  return ::stat(in.c_str(), &a) == 0 && ::stat(out.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

}  // namespace

int cmd_convert(int argc, char** argv) {
  bool salvage = false;
  std::vector<std::string> files;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--salvage")
      salvage = true;
    else if (a.size() > 1 && a[0] == '-')
      return cli::usage_error("convert", cli::unknown_option("convert", a));
    else
      files.push_back(a);
  }
  if (files.size() != 2)
    return cli::usage_error("convert", files.size() < 2 ? "expected IN and OUT" : "unexpected argument '" + files[2] + "'");
  const std::string in = files[0], out = files[1];
  if (same_file(in, out)) return cli::usage_error("convert", "OUT '" + out + "' is IN '" + in + "' itself; writing it would destroy it");
  if (const std::string why = not_writable_as_file(out); !why.empty()) return cli::usage_error("convert", "OUT '" + out + "' " + why);
  const bool from_rec = rec::Reader::is_recording(in);
  if (!from_rec && !(ends_with(in, ".csv") && ends_with(out, ".sfrec"))) {
    std::fprintf(stderr, "strainflow convert: '%s' is not a recording, and '%s' -> '%s' is not .csv -> .sfrec\n",
                 in.c_str(), in.c_str(), out.c_str());
    return cli::kExitUsage;
  }
  // Written beside OUT and renamed at the end: OUT is whole or untouched.
  const std::string tmp = out + ".partial-" + std::to_string(::getpid());
  try {
    const uint64_t n = from_rec ? rec_to_csv(in, tmp, salvage) : csv_to_rec(in, tmp);
    if (std::rename(tmp.c_str(), out.c_str()) != 0)
      throw std::runtime_error("renaming '" + tmp + "' to '" + out + "': " + std::strerror(errno));
    std::fprintf(stderr, "strainflow convert: %s -> %s: %llu scans\n", in.c_str(), out.c_str(),
                 static_cast<unsigned long long>(n));
    return cli::kExitCompleted;
  } catch (const std::exception& e) {
    std::remove(tmp.c_str());
    std::fprintf(stderr, "strainflow convert: %s\n", e.what());
    return cli::kExitFailed;
  }
}

}  // namespace sf
