// SPDX-License-Identifier: Apache-2.0
// Blocks laid out as the engine lays them out: column-major, each channel
// contiguous across scans, with a stride padded off powers of two. The
// engine's pool and the plugin harness both take their blocks from here.
#pragma once

#include <strainflow/abi.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sf {

// Doubles between consecutive columns of a block of `scans` scans: rounded
// up to a cache line, plus one line. With a power-of-two stride every
// column of a block would map to the same L1 set, and a stage reading 14
// columns and writing 21 would thrash it (measured: the chain stage ran 2x
// slower).
inline size_t column_stride(size_t scans) { return (scans + 7) / 8 * 8 + 8; }

class BlockArena {
 public:
  BlockArena(size_t n_blocks, uint32_t block_size, size_t n_columns, size_t n_flag_columns)
      : stride_(column_stride(block_size)),
        ncol_(std::max<size_t>(1, n_columns)),
        nflag_(std::max<size_t>(1, n_flag_columns)),
        data_(n_blocks * ncol_ * stride_, 0.0),
        seq_(n_blocks * stride_, 0),
        t_ns_(n_blocks * stride_, 0),
        flags_(n_blocks * nflag_ * stride_, 0) {}

  // What `n_blocks` such blocks take, in bytes.
  static uint64_t bytes(size_t n_blocks, uint32_t block_size, size_t n_columns, size_t n_flag_columns) {
    const uint64_t stride = column_stride(block_size);
    const uint64_t per_scan = 8 * std::max<uint64_t>(1, n_columns) + 8 + 8 + 4 * std::max<uint64_t>(1, n_flag_columns);
    return static_cast<uint64_t>(n_blocks) * stride * per_scan;
  }

  // Block i, empty (n = 0).
  sf_block block(size_t i) {
    return sf_block{0,
                    static_cast<uint32_t>(stride_),
                    data_.data() + i * ncol_ * stride_,
                    seq_.data() + i * stride_,
                    t_ns_.data() + i * stride_,
                    flags_.data() + i * nflag_ * stride_,
                    {}};
  }
  size_t stride() const { return stride_; }
  size_t flag_columns() const { return nflag_; }  // at least one

 private:
  size_t stride_, ncol_, nflag_;
  std::vector<double> data_;
  std::vector<uint64_t> seq_;
  std::vector<int64_t> t_ns_;
  std::vector<uint32_t> flags_;
};

}  // namespace sf
