// SPDX-License-Identifier: Apache-2.0
// strainflow plugin SDK: sf::Node, the base of every plugin class.
#pragma once

#include <strainflow/abi.h>

#include <atomic>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>
#include <vector>

namespace sf {

// Base of every plugin class. Constructors declare the channels in inputs_
// and outputs_; bind() receives where they live.
class Node {
 public:
  virtual ~Node() = default;

  virtual void bind(const sf_binding& b) { binding_ = b; }
  virtual void start() {}
  virtual void stop() {}
  // Drivers.
  virtual int read(sf_block&, uint32_t /*max*/, int64_t /*timeout_ns*/) { return fail("this plugin is not a driver"); }
  // Stages and sinks.
  virtual int process(sf_block&) { return fail("this plugin does not process blocks"); }
  virtual void flush() {}

  // For the trampolines.
  sf_io io_table() {
    in_ptrs_.clear();
    out_ptrs_.clear();
    for (auto& s : inputs_) in_ptrs_.push_back(s.c_str());
    for (auto& s : outputs_) out_ptrs_.push_back(s.c_str());
    return sf_io{static_cast<uint32_t>(in_ptrs_.size()), in_ptrs_.data(), static_cast<uint32_t>(out_ptrs_.size()),
                 out_ptrs_.data(), decimation_};
  }
  const std::string& last_error() const { return error_; }
  // The node's own counters (abi.h's `counters`): a relaxed snapshot.
  uint32_t counters(const char** names, double* values, uint32_t max) const {
    const auto n = static_cast<uint32_t>(counter_names_.size());
    for (uint32_t k = 0; k < n && k < max; ++k) {
      names[k] = counter_names_[k].c_str();
      values[k] = counter_values_[k].load(std::memory_order_relaxed);
    }
    return n;
  }

 protected:
  // Hot-path failure: remember why, return SF_ERROR. (Allocation here is
  // acceptable: the pipeline is stopping.)
  int fail(const std::string& why) {
    error_ = why;
    return SF_ERROR;
  }
  // The node's own counters, reported under it in the run's summary and
  // --stats-json (ABI 2.1). Declared in the constructor, in the order they
  // are reported; then counted on the hot path, which only the node's own
  // thread does (a relaxed load and store: one writer, readers anywhere).
  size_t add_counter(std::string name) {
    counter_names_.push_back(std::move(name));
    counter_values_.emplace_back(0.0);
    return counter_names_.size() - 1;
  }
  void count(size_t k, double by = 1) {
    auto& c = counter_values_[k];
    c.store(c.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
  }
  void set_counter(size_t k, double v) { counter_values_[k].store(v, std::memory_order_relaxed); }
  double counter(size_t k) const { return counter_values_[k].load(std::memory_order_relaxed); }

  int32_t in_col(size_t i) const { return binding_.input_cols[i]; }
  int32_t out_col(size_t i) const { return binding_.output_cols[i]; }

  std::vector<std::string> inputs_;
  std::vector<std::string> outputs_;
  uint32_t decimation_ = 0;  // stages: keep one scan in N (the host does the copying); 0 or 1: all
  sf_binding binding_{};

 private:
  std::string error_;
  std::vector<const char*> in_ptrs_, out_ptrs_;
  std::deque<std::string> counter_names_;  // a deque: the names' c_str() stay put
  std::deque<std::atomic<double>> counter_values_;
};

}  // namespace sf
