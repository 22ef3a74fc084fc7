// SPDX-License-Identifier: Apache-2.0
// dds sink: publishes the end-effector state, the link tips or raw scan
// blocks over Cyclone DDS (issue 5). Per-topic QoS from the graph. A
// reliable writer blocks at most max_block_ms for slow readers; past that
// the sample is counted as undelivered and the pipeline goes on, so a slow
// or absent subscriber costs counted losses, not a stalled pipeline (put a
// `drop` edge in front of this sink for live boards).
#include <strainflow/channels.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include "formats/dds/dds_params.hpp"

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_enum("topic", "state|tips|raw", "state",
                   "state: EECP pose per scan; tips: link tip values per scan; raw: blocks of raw scans"),
    STRAINFLOW_DDS_PARAMS("sensor"),
    sf::param_double("max_block_ms", "ms", "1000", 0, 60000, "reliable: longest a write waits for readers"),
    sf::param_int("scans_per_sample", "scans", "1024", 1, 65536, "raw: scans batched into one sample"),
    sf::param_list("extra", "", "raw: channels after the robot's scan channels (comma-separated or a list)"),
    sf::param_int("wait_readers", "", "0", 0, 1000, "at start, wait for this many matched readers (up to wait_ms)"),
    sf::param_double("wait_ms", "ms", "5000", 0, 600000, "how long start waits for readers"),
    sf::param_bool("pack", "true",
                   "pack the samples of one pipeline block into few network messages, flushed at the block's end"),
};

class DdsSink : public sf::Node {
 public:
  static constexpr const char* kHints = "io";  // writes files or sockets: a thread of its own under threads: auto
  static constexpr size_t kMaxJoints = 64, kMaxTips = 384;  // the IDL's sequence bounds

 public:
  DdsSink(const sf::Params& p, const sf_robot& robot) {
    topic_ = sf::dds::parse_topic(p.str("topic"));
    robot_id_ = static_cast<uint32_t>(p.integer("robot_id"));
    domain_ = static_cast<uint32_t>(p.integer("domain"));
    partition_ = sf::dds::partition_from(p);
    qos_ = sf::dds::qos_from(p);
    qos_.max_block_ms = p.num("max_block_ms");
    qos_.user_data = "robot " + std::to_string(robot_id_);  // discovery tells other sinks whose samples these are
    spp_ = static_cast<uint32_t>(p.integer("scans_per_sample"));
    wait_readers_ = static_cast<uint32_t>(p.integer("wait_readers"));
    wait_ms_ = p.num("wait_ms");
    pack_ = p.flag("pack");
    switch (topic_) {
      case sf::dds::Topic::kState: {
        // The EECP and every joint's deflected origin, as the chain gives
        // them (in the base link's frame; in the world's after global):
        // x .. rz, then p_<joint>_ for every joint, base to EECP.
        inputs_ = {"t"};
        for (auto& c : sf::channels::eecp_outputs()) inputs_.push_back(c);
        for (auto& c : sf::channels::joint_positions(robot)) inputs_.push_back(c);
        joints_.resize(robot.n_joints);
        if (joints_.size() > kMaxJoints)
          throw sf::ParamError("topic", "state carries at most " + std::to_string(kMaxJoints) +
                                            " joints (strainflow_types.idl); this arm has " +
                                            std::to_string(joints_.size()));
        break;
      }
      case sf::dds::Topic::kTips:
        inputs_ = sf::channels::all_tips(robot);
        tips_.resize(inputs_.size());
        if (tips_.size() > kMaxTips)
          throw sf::ParamError("topic", "tips carries at most " +
                                            std::to_string(kMaxTips / sf::channels::kTipQuantities) +
                                            " flexible links (strainflow_types.idl); this arm has " +
                                            std::to_string(tips_.size() / sf::channels::kTipQuantities));
        break;
      default:
        inputs_ = sf::channels::robot_scan(robot);
        for (auto& c : p.list("extra")) inputs_.push_back(c);
    }
  }

  void start() override {
    // Write batching: samples queue in the writer until dds_write_flush,
    // at the end of every block below (3x the samples/s of one network
    // message per sample, measured with bench_dds).
    ep_ = std::make_unique<sf::dds::Endpoint>(domain_, partition_, topic_, qos_, true, pack_);
    if (topic_ == sf::dds::Topic::kRaw) {
      seq_.resize(spp_);
      t_.resize(spp_);
      samples_.resize(static_cast<size_t>(spp_) * inputs_.size());
      cols_.resize(inputs_.size());
    }
    undelivered_ = 0;
    if (wait_readers_ && !ep_->wait_matched(wait_readers_, wait_ms_))
      std::fprintf(stderr, "dds sink: %s: no %u matched reader(s) after %.0f ms, publishing anyway\n",
                   sf::dds::topic_name(topic_), wait_readers_, wait_ms_);
  }

  int process(sf_block& b) override {
    const char* bad = ep_->incompatible_qos();
    if (bad)
      std::fprintf(stderr, "dds sink: %s: a reader requested QoS incompatible with this writer: %s\n",
                   sf::dds::topic_name(topic_), bad);
    // Discovery news, at most every half second: a twin writer of this robot.
    if (const int64_t now = sf::mono_ns(); now - last_twin_check_ns_ > 500'000'000) {
      last_twin_check_ns_ = now;
      if (const std::string twin = ep_->twin_writer(); !twin.empty())
        std::fprintf(stderr, "dds sink: %s\n", twin.c_str());
    }
    int rc = SF_OK;
    switch (topic_) {
      case sf::dds::Topic::kState:
        rc = write_state(b);
        break;
      case sf::dds::Topic::kTips:
        rc = write_tips(b);
        break;
      default:
        rc = write_raw(b);
    }
    if (pack_) dds_write_flush(ep_->entity());  // returns nothing in Cyclone 0.10
    return rc;
  }

  void stop() override {
    // Deleting the writer discards what matched reliable readers have not
    // yet acknowledged: the run's last samples. Wait for them, within a bound.
    if (ep_ && dds_wait_for_acks(ep_->entity(), DDS_SECS(2)) == DDS_RETCODE_TIMEOUT)
      std::fprintf(stderr, "dds sink: %s: the last samples were not acknowledged by every reader within 2 s\n",
                   sf::dds::topic_name(topic_));
    if (undelivered_)
      std::fprintf(stderr, "dds sink: %s: %llu samples not delivered within max_block_ms\n",
                   sf::dds::topic_name(topic_), static_cast<unsigned long long>(undelivered_));
    ep_.reset();
  }

 private:
  int write(const void* sample) {
    const dds_return_t rc = dds_write(ep_->entity(), sample);
    if (rc == DDS_RETCODE_TIMEOUT) {
      ++undelivered_;
      return SF_OK;
    }
    if (rc < 0) return fail(std::string("dds_write(") + sf::dds::topic_name(topic_) + "): " + dds_strretcode(rc));
    return SF_OK;
  }

  int write_state(sf_block& b) {
    namespace ch = sf::channels;
    // inputs_: t, the EECP's three vectors, then the joints', three
    // components each (the constructor).
    const double* t = sf::column(b, in_col(0));
    auto vec = [&](size_t v, uint32_t i) {
      return strainflow_Vec3{sf::column(b, in_col(1 + 3 * v))[i], sf::column(b, in_col(2 + 3 * v))[i],
                             sf::column(b, in_col(3 + 3 * v))[i]};
    };
    strainflow_EndEffectorState s{};
    s.robot_id = robot_id_;
    s.joints._buffer = joints_.data();
    s.joints._length = s.joints._maximum = static_cast<uint32_t>(joints_.size());
    s.joints._release = false;
    for (uint32_t i = 0; i < b.n; ++i) {
      s.seq = b.seq[i];
      s.t_acq_ns = b.t_ns[i];
      s.t = t[i];
      s.position = vec(ch::kPosition, i);
      s.deflection = vec(ch::kDeflection, i);
      s.rotation = vec(ch::kRotation, i);
      for (size_t j = 0; j < joints_.size(); ++j) joints_[j] = vec(ch::kEecpVectors + j, i);
      uint32_t fl = 0;
      for (uint32_t f = 0; f < binding_.n_visible_flags; ++f)
        fl |= sf::flag_column(b, binding_.visible_flag_cols[f])[i];
      s.flags = fl;
      if (const int rc = write(&s); rc < 0) return rc;
    }
    return SF_OK;
  }

  int write_tips(sf_block& b) {
    strainflow_LinkTips s{};
    s.robot_id = robot_id_;
    s.tips._buffer = tips_.data();
    s.tips._length = s.tips._maximum = static_cast<uint32_t>(tips_.size());
    s.tips._release = false;
    for (uint32_t i = 0; i < b.n; ++i) {
      s.seq = b.seq[i];
      s.t_acq_ns = b.t_ns[i];
      for (size_t k = 0; k < tips_.size(); ++k) tips_[k] = sf::column(b, in_col(k))[i];
      if (const int rc = write(&s); rc < 0) return rc;
    }
    return SF_OK;
  }

  // Raw scans, batched: a sample never waits for the next pipeline block,
  // so a batch holds at most min(scans_per_sample, the block's scans).
  int write_raw(sf_block& b) {
    const size_t nch = inputs_.size();
    for (uint32_t first = 0; first < b.n; first += spp_) {
      const uint32_t n = std::min(spp_, b.n - first);
      std::copy_n(b.seq + first, n, seq_.data());
      std::copy_n(b.t_ns + first, n, t_.data());
      transpose(b, first, n);
      strainflow_ScanBlock s{};
      s.robot_id = robot_id_;
      s.first_seq = seq_[0];
      s.count = n;
      s.channel_count = static_cast<uint32_t>(nch);
      s.seq = dds_sequence_unsigned_long_long{n, n, seq_.data(), false};
      s.t_acq_ns = dds_sequence_long_long{n, n, t_.data(), false};
      s.samples =
          dds_sequence_double{static_cast<uint32_t>(n * nch), static_cast<uint32_t>(n * nch), samples_.data(), false};
      if (const int rc = write(&s); rc < 0) return rc;
    }
    return SF_OK;
  }

  // The block's columns into the sample's scan-major rows, in tiles of
  // kTile scans: each column gives one cache line, each row is written
  // whole. A scan at a time (one double from every column) ran 13% slower
  // through bench_dds with the publisher on one thread.
  void transpose(const sf_block& b, uint32_t first, uint32_t n) {
    constexpr uint32_t kTile = 8;
    const size_t nch = cols_.size();
    for (size_t c = 0; c < nch; ++c) cols_[c] = sf::column(b, in_col(c)) + first;
    double* out = samples_.data();
    uint32_t i = 0;
    for (; i + kTile <= n; i += kTile) {
      double* rows = out + static_cast<size_t>(i) * nch;
      for (size_t c = 0; c < nch; ++c) {
        const double* col = cols_[c] + i;
        for (uint32_t k = 0; k < kTile; ++k) rows[k * nch + c] = col[k];
      }
    }
    for (; i < n; ++i)
      for (size_t c = 0; c < nch; ++c) out[static_cast<size_t>(i) * nch + c] = cols_[c][i];
  }

  sf::dds::Topic topic_;
  uint32_t robot_id_ = 0, domain_ = 0, spp_ = 1024, wait_readers_ = 0;
  bool pack_ = true;
  double wait_ms_ = 0;
  std::string partition_;
  sf::dds::QosSpec qos_;
  std::unique_ptr<sf::dds::Endpoint> ep_;
  std::vector<uint64_t> seq_;
  std::vector<int64_t> t_;
  std::vector<double> samples_;
  std::vector<const double*> cols_;      // the raw inputs' columns, from the batch's first scan
  std::vector<strainflow_Vec3> joints_;  // a State sample's joints, filled in place
  std::vector<double> tips_;             // a Tips sample's values, filled in place
  uint64_t undelivered_ = 0;
  int64_t last_twin_check_ns_ = 0;
};

}  // namespace

STRAINFLOW_PLUGIN(DdsSink, SF_KIND_SINK, "dds", "1.0", "sink",
                  "publishes the EECP state, link tips or raw scan blocks over Cyclone DDS", kParams)
