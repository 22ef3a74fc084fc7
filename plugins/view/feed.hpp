// SPDX-License-Identifier: Apache-2.0
// What the view sink hands its server: batches of kept scans, through two
// lock-free single-producer/single-consumer rings of slot indices (ready
// and free), so the pipeline's thread never waits for a viewer.
#pragma once

#include <strainflow/abi.h>
#include <strainflow/spsc_queue.hpp>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace sf::view {

struct ArmShape;  // encode.hpp: what draws the arm

// The columns the view shows, picked at bind from what is visible. Each
// group lists positions into `names` (the batch's row layout); a group is
// empty when its channels are not all visible.
struct Layout {
  std::vector<std::string> names;        // kept channels, in row order
  std::vector<int32_t> cols;             // their block columns
  std::vector<int> eecp;                 // x y z dx dy dz rx ry rz (in `frame`)
  std::vector<int> tips;                 // every flexible link's <prefix>_u .. _tz
  std::vector<int> joints;               // every moving joint's channel, in chain order
  std::vector<std::string> joint_units;  // each joint's unit (rad, m)
  std::vector<int> strains;              // every strain channel of the robot that is visible
  // Every joint's deflected origin p_<joint>_x .. (in the base link's
  // frame), drawn with `shape`.
  std::vector<int> chain;
  std::shared_ptr<const ArmShape> shape;
  std::string frame = "base_link";  // the frame of /eecp, /arm and /scene: the robot's base link
  bool z_up = true;                 // the base link has z up (REP 103), or y (the paper's G)
  std::vector<int32_t> flag_cols;   // the flag columns on the path
  size_t width() const { return names.size(); }
};

struct Batch {
  uint32_t n = 0;
  std::vector<uint64_t> seq;
  std::vector<int64_t> t_ns;
  std::vector<uint32_t> flags;  // OR of the path's flag columns
  std::vector<double> v;        // row-major: scan k's channels at v[k * width]
};

class Feed {
 public:
  Feed(size_t slots, size_t scans_per_batch, size_t width) : ready_(slots), free_(slots), slots_(ready_.capacity()) {
    for (uint32_t i = 0; i < slots_.size(); ++i) {
      Batch& b = slots_[i];
      b.seq.resize(scans_per_batch);
      b.t_ns.resize(scans_per_batch);
      b.flags.resize(scans_per_batch);
      b.v.resize(scans_per_batch * width);
      if (i > 0) free_.try_push(i);  // slot 0 starts as the producer's own
    }
  }
  size_t scans_per_batch() const { return slots_.empty() ? 0 : slots_[0].seq.size(); }

  // Producer (the sink's thread).
  Batch& current() { return slots_[current_]; }
  // Hands the current batch over and takes a fresh one; when none is free
  // (the server is behind), keeps the slot and counts the batch as lost.
  void publish() {
    uint32_t next;
    if (!free_.try_pop(next)) {
      lost_batches_.store(lost_batches_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
      slots_[current_].n = 0;
      return;
    }
    ready_.try_push(current_);  // cannot fail: a slot is in exactly one place
    current_ = next;
    slots_[current_].n = 0;
  }
  uint64_t lost_batches() const { return lost_batches_.load(std::memory_order_relaxed); }

  // Consumer (the server's thread): the next ready batch, or nullptr; give
  // it back with release() when encoded.
  const Batch* take(uint32_t& slot) { return ready_.try_pop(slot) ? &slots_[slot] : nullptr; }
  void release(uint32_t slot) { free_.try_push(slot); }

 private:
  SpscQueue<uint32_t> ready_, free_;
  std::vector<Batch> slots_;
  uint32_t current_ = 0;
  std::atomic<uint64_t> lost_batches_{0};
};

}  // namespace sf::view
