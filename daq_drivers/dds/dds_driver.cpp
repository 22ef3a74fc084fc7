// SPDX-License-Identifier: Apache-2.0
// dds driver: subscribes to raw scan blocks (the dds sink's `topic: raw`)
// and feeds them into a pipeline with their sequence numbers and
// timestamps, so acquisition runs on the machine wired to the board and
// estimation anywhere on the network. Cyclone does not report lost
// samples; the engine sees them as sequence gaps and every sink counts them.
#include <strainflow/channels.hpp>

#include <cstring>
#include <memory>

#include "formats/dds/dds_params.hpp"

namespace {

constexpr sf_param_desc kParams[] = {
    STRAINFLOW_DDS_PARAMS("reliable"),
    sf::param_list("extra", "", "channels after the robot's scan channels, as the publisher's extra"),
    sf::param_bool("restamp", "false",
                   "stamp scans with the time they arrive here (for latency across hosts, whose clocks differ)"),
};

class DdsDriver : public sf::Node {
 public:
  DdsDriver(const sf::Params& p, const sf_robot& robot) {
    robot_id_ = static_cast<uint32_t>(p.integer("robot_id"));
    domain_ = static_cast<uint32_t>(p.integer("domain"));
    partition_ = sf::dds::partition_from(p);
    qos_ = sf::dds::qos_from(p);
    restamp_ = p.flag("restamp");
    outputs_ = sf::channels::robot_scan(robot);
    for (auto& c : p.list("extra")) outputs_.push_back(c);
  }

  void start() override {
    ep_ = std::make_unique<sf::dds::Endpoint>(domain_, partition_, sf::dds::Topic::kRaw, qos_, false);
    ws_ = sf::dds::check(dds_create_waitset(ep_->participant()), "dds_create_waitset");
    rc_ = sf::dds::check(dds_create_readcondition(ep_->entity(), DDS_ANY_STATE), "dds_create_readcondition");
    sf::dds::check_rc(dds_waitset_attach(ws_, rc_, 0), "dds_waitset_attach");
    pending_ = 0;
    next_ = 0;
  }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    if (next_ >= pending_) {
      const int rc = receive(timeout_ns);
      if (rc != SF_OK || next_ >= pending_) return rc;
    }
    const size_t nch = outputs_.size();
    while (max > 0 && next_ < pending_) {
      const uint32_t i = b.n++;
      for (size_t c = 0; c < nch; ++c) sf::column(b, out_col(c))[i] = samples_[next_ * nch + c];
      b.seq[i] = seq_[next_];
      b.t_ns[i] = restamp_ ? sf::mono_ns() : t_[next_];
      ++next_;
      --max;
    }
    return SF_OK;
  }

  void stop() override {
    ep_.reset();  // deleting the participant deletes the reader, waitset and condition
  }

 private:
  // Waits for one sample of our robot and copies it out of the loan.
  int receive(int64_t timeout_ns) {
    const dds_return_t n = dds_waitset_wait(ws_, nullptr, 0, timeout_ns > 0 ? timeout_ns : 0);
    if (n < 0) return fail(std::string("dds_waitset_wait: ") + dds_strretcode(n));
    if (const char* bad = ep_->incompatible_qos())
      std::fprintf(stderr, "dds driver: a writer offers QoS incompatible with this reader: %s\n", bad);
    void* buf[1] = {nullptr};
    dds_sample_info_t info[1];
    const dds_return_t got = dds_take(rc_, buf, info, 1, 1);
    if (got < 0) return fail(std::string("dds_take: ") + dds_strretcode(got));
    if (got == 0) return SF_OK;
    int result = SF_OK;
    if (info[0].valid_data) {
      const auto* s = static_cast<const strainflow_ScanBlock*>(buf[0]);
      if (s->robot_id == robot_id_) {
        const std::string why = sf::dds::take_scan_block(*s, outputs_.size(), seq_, t_, samples_);
        if (!why.empty()) {
          result = fail(why);
        } else {
          pending_ = s->count;
          next_ = 0;
        }
      }
    }
    const dds_return_t lr = dds_return_loan(rc_, buf, got);
    if (lr < 0 && result == SF_OK) return fail(std::string("dds_return_loan: ") + dds_strretcode(lr));
    return result;
  }

  uint32_t robot_id_ = 0, domain_ = 0;
  std::string partition_;
  sf::dds::QosSpec qos_;
  bool restamp_ = false;
  std::unique_ptr<sf::dds::Endpoint> ep_;
  dds_entity_t ws_ = 0, rc_ = 0;
  std::vector<uint64_t> seq_;
  std::vector<int64_t> t_;
  std::vector<double> samples_;
  size_t pending_ = 0, next_ = 0;
};

}  // namespace

STRAINFLOW_PLUGIN(DdsDriver, SF_KIND_DRIVER, "dds_in", "1.0", "driver",
                  "subscribes to raw scan blocks over Cyclone DDS and feeds them into the pipeline", kParams)
