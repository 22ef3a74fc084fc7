// strainflow convert: a recording (.sfrec) to a Scan CSV and back.
#include "convert.hpp"

#include <strainflow/recording.hpp>

#include <charconv>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"

namespace sf {

namespace {

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

// Returns the number of scans written.
uint64_t rec_to_csv(const std::string& in, const std::string& out) {
  rec::Reader r(in);
  std::FILE* f = std::fopen(out.c_str(), "w");
  if (!f) throw std::runtime_error("cannot create '" + out + "'");
  std::string line = "seq";
  for (const auto& c : r.header().channels) line += "," + c;
  std::fprintf(f, "%s\n", line.c_str());
  rec::BlockData b;
  uint64_t scans = 0;
  char buf[64];
  rec::Reader::Status st;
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
  if (std::fclose(f) != 0) throw std::runtime_error("writing '" + out + "' failed");
  if (st == rec::Reader::Status::kTruncated) std::fprintf(stderr, "strainflow convert: %s\n", r.truncation().c_str());
  return scans;
}

uint64_t csv_to_rec(const std::string& in, const std::string& out) {
  std::ifstream f(in);
  if (!f) throw std::runtime_error("cannot open '" + in + "'");
  std::string line;
  if (!std::getline(f, line)) throw std::runtime_error(in + ": empty (expected a header row)");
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
    if (line.empty()) continue;
    const char* p = line.c_str();
    const char* end = p + line.size();
    uint64_t seq = scans;
    for (int c = 0; c < col; ++c) {
      double v = 0;
      const auto r = std::from_chars(p, end, v);
      if (r.ec != std::errc())
        throw std::runtime_error(in + ":" + std::to_string(line_no) + ": column " + std::to_string(c + 1) + ": not a number");
      if (c == seq_col)
        seq = static_cast<uint64_t>(v);
      else
        b.samples.push_back(v);
      p = r.ptr;
      if (c + 1 < col) {
        if (p == end || *p != ',')
          throw std::runtime_error(in + ":" + std::to_string(line_no) + ": expected " + std::to_string(col) + " columns");
        ++p;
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

}  // namespace

int cmd_convert(int argc, char** argv) {
  if (argc != 4) return cli::usage_error("convert", argc < 4 ? "expected IN and OUT" : "unexpected argument '" + std::string(argv[4]) + "'");
  for (int i = 2; i < 4; ++i)
    if (argv[i][0] == '-' && argv[i][1]) return cli::usage_error("convert", cli::unknown_option("convert", argv[i]));
  const std::string in = argv[2], out = argv[3];
  try {
    uint64_t n = 0;
    if (rec::Reader::is_recording(in)) {
      n = rec_to_csv(in, out);
    } else if (ends_with(in, ".csv") && ends_with(out, ".sfrec")) {
      n = csv_to_rec(in, out);
    } else {
      std::fprintf(stderr, "strainflow convert: '%s' is not a recording, and '%s' -> '%s' is not .csv -> .sfrec\n",
                   in.c_str(), in.c_str(), out.c_str());
      return 2;
    }
    std::fprintf(stderr, "strainflow convert: %s -> %s: %llu scans\n", in.c_str(), out.c_str(),
                 static_cast<unsigned long long>(n));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow convert: %s\n", e.what());
    return 1;
  }
}

}  // namespace sf
