// SPDX-License-Identifier: Apache-2.0
// record sink: raw scans to a strainflow recording (.sfrec, format in
// formats/recording/include/strainflow/recording.hpp): a header with the channel map,
// units, calibration, the robot and the graph that produced it; then one
// CRC-checked block per pipeline block, append-only, fdatasync'd every
// sync_s, so a crash loses at most the last unsynced interval and a cut
// tail is detected on replay, never misread.
#include <strainflow/robot.h>
#include <strainflow/plugin.hpp>
#include <strainflow/recording.hpp>

#include <memory>

namespace {

constexpr sf_param_desc kParams[] = {
    sf_param_desc{"path", SF_PARAM_STRING, "", nullptr, 0, 0, nullptr,
                  "recording to write (created or truncated at start)", SF_PARAM_REQUIRED | SF_PARAM_OUTPUT_FILE},
    sf::param_double("sync_s", "s", "1", 0, 3600,
                     "fdatasync at most this long after a block was written (0: every block)"),
    sf::param_string("calibration", "", "calibration notes stored in the header (free text)"),
};

class Record : public sf::Node {
 public:
  static constexpr const char* kHints = "io";  // writes files or sockets: a thread of its own under threads: auto

 public:
  Record(const sf::Params& p, const sf_robot& robot)
      : robot_(robot), path_(p.str("path")), sync_s_(p.num("sync_s")), calibration_(p.str("calibration")) {
    if (path_.empty()) throw sf::ParamError("path", "must not be empty");
    inputs_ = {"*"};
  }

  void bind(const sf_binding& b) override {
    Node::bind(b);
    sf::rec::header_from_binding(b, calibration_, header_, cols_, &robot_);
  }

  void start() override {
    header_.mono_to_epoch_ns = sf::rec::measure_epoch_offset_ns();  // for log times on the Unix epoch (convert)
    w_ = std::make_unique<sf::rec::Writer>(path_, header_, sync_s_);
    d_.channels = static_cast<uint32_t>(cols_.size());
  }

  int process(sf_block& b) override {
    sf::rec::from_block(b, binding_, cols_, d_);
    const std::string e = w_->write(d_);
    return e.empty() ? SF_OK : fail(e);
  }

  void flush() override {
    if (w_) {
      const std::string e = w_->sync();
      if (!e.empty()) throw std::runtime_error(e);
    }
  }
  void stop() override { w_.reset(); }

 private:
  sf_robot robot_;  // valid until destroy(): for the joints' units
  std::string path_;
  double sync_s_;
  std::string calibration_;
  sf::rec::Header header_;
  std::vector<int32_t> cols_;
  std::unique_ptr<sf::rec::Writer> w_;
  sf::rec::BlockData d_;
};

}  // namespace

STRAINFLOW_PLUGIN(Record, SF_KIND_SINK, "record", "1.0", "sink",
                  "records raw scans to a CRC-checked, append-only strainflow recording (.sfrec)", kParams)
