// SPDX-License-Identifier: Apache-2.0
// Single-bit flips in a finished MCAP file the product wrote (the sim
// through the mcap sink, fuzz/data/product.mcap): each input names the bits
// to flip (4 bytes each, little-endian, taken modulo the file's bits). The
// reader must refuse the damaged file or read every scan exactly as in the
// undamaged one; a read that ends with fewer scans, other values or a
// cut, and no error, is a finding (abort). With salvage it must not crash.
#include <strainflow/mcap_scans.hpp>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_support.hpp"

namespace {

constexpr size_t kTail = 9 + 20 + 8;  // the footer record and the magic after it

struct Scans {
  std::vector<uint64_t> seq;
  std::vector<double> samples;
  bool whole = false;  // ended with kEnd
};

Scans read_all(const std::string& path, bool salvage) {
  Scans s;
  sf::mcap::ScanReader r(path, salvage);
  sf::rec::BlockData b;
  sf::rec::ReadStatus st;
  for (int k = 0; k < 100000 && (st = r.next(b)) == sf::rec::ReadStatus::kBlock; ++k) {
    s.seq.insert(s.seq.end(), b.seq.begin(), b.seq.end());
    s.samples.insert(s.samples.end(), b.samples.begin(), b.samples.end());
  }
  s.whole = st == sf::rec::ReadStatus::kEnd;
  return s;
}

const std::string& base() {
  static const std::string bytes = [] {
    std::ifstream f(STRAINFLOW_FUZZ_DATA "/product.mcap", std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    if (ss.str().empty()) std::abort();  // the base file is part of the target
    return ss.str();
  }();
  return bytes;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const Scans truth = [] {
    const std::string p =
        sf::fuzz::write_input("mcap_flip_base", reinterpret_cast<const uint8_t*>(base().data()), base().size());
    return read_all(p, false);
  }();
  std::string bytes = base();
  const uint64_t bits = uint64_t{bytes.size()} * 8;
  bool tail = false;  // a flip in the footer or the magic after it
  for (size_t i = 0; i + 4 <= size && i < 16; i += 4) {
    uint32_t v;
    std::memcpy(&v, data + i, 4);
    const uint64_t bit = v % bits;
    bytes[bit / 8] = static_cast<char>(bytes[bit / 8] ^ (1u << (bit % 8)));
    tail = tail || bit / 8 + kTail >= bytes.size();
  }
  const std::string path =
      sf::fuzz::write_input("mcap_flip", reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  if (path.empty()) return 0;
  try {
    const Scans got = read_all(path, false);
    // One flip must never pass unseen; several may cancel out (a flip and
    // its undo), which is the same file. Only a file without its footer and
    // magic looks cut, as a killed writer leaves one: then what is read must
    // be the first scans, exactly (the reader says it is cut).
    const bool prefix = got.seq.size() <= truth.seq.size() && got.samples.size() <= truth.samples.size() &&
                        std::equal(got.seq.begin(), got.seq.end(), truth.seq.begin()) &&
                        (got.samples.empty() || std::memcmp(got.samples.data(), truth.samples.data(),
                                                            got.samples.size() * sizeof(double)) == 0);
    const bool same =
        prefix && got.whole && got.seq.size() == truth.seq.size() && got.samples.size() == truth.samples.size();
    if (!same && !(tail && !got.whole && prefix)) std::abort();
  } catch (const std::runtime_error&) {
  }
  try {
    read_all(path, true);
  } catch (const std::runtime_error&) {
  }
  return 0;
}
