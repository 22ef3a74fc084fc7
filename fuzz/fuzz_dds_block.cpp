// SPDX-License-Identifier: Apache-2.0
// A received DDS ScanBlock into the dds_in driver's scans: whatever counts
// and sequence lengths a publisher sends (the first bytes), the block is
// taken whole and consistent, or refused with a message; never read past
// what it carries.
#include <cstdint>
#include <cstring>
#include <vector>

#include "formats/dds/dds_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  struct Head {
    uint32_t count, channel_count, seq_len, t_len, samples_len, expect;
  } h{};
  if (size < sizeof h) return 0;
  std::memcpy(&h, data, sizeof h);
  data += sizeof h;
  size -= sizeof h;
  // The sequences hold what the bytes give (their lengths may say more: a
  // hostile sample claims more than it carries, and that must be refused).
  const size_t words = size / 8;
  std::vector<uint64_t> seq(std::min<size_t>(h.seq_len, words));
  std::vector<int64_t> t(std::min<size_t>(h.t_len, words));
  std::vector<double> samples(std::min<size_t>(h.samples_len, words));
  if (!seq.empty()) std::memcpy(seq.data(), data, seq.size() * 8);
  if (!t.empty()) std::memcpy(t.data(), data, t.size() * 8);
  if (!samples.empty()) std::memcpy(samples.data(), data, samples.size() * 8);
  strainflow_ScanBlock s{};
  s.count = h.count;
  s.channel_count = h.channel_count;
  s.seq = dds_sequence_unsigned_long_long{static_cast<uint32_t>(seq.size()), static_cast<uint32_t>(seq.size()),
                                          seq.data(), false};
  s.t_acq_ns =
      dds_sequence_long_long{static_cast<uint32_t>(t.size()), static_cast<uint32_t>(t.size()), t.data(), false};
  s.samples = dds_sequence_double{static_cast<uint32_t>(samples.size()), static_cast<uint32_t>(samples.size()),
                                  samples.data(), false};
  std::vector<uint64_t> oseq;
  std::vector<int64_t> ot;
  std::vector<double> osamples;
  const size_t channels = 1 + h.expect % 64;
  if (sf::dds::take_scan_block(s, channels, oseq, ot, osamples).empty() &&
      (oseq.size() != s.count || osamples.size() != static_cast<size_t>(s.count) * channels))
    __builtin_trap();  // taken but inconsistent
  return 0;
}
