// condition: the filter stage. This first version scales strain channels
// (a logger writing microstrain uses scale: 1e-6), removes the mean of the
// first zero_scans scans from every strain channel (offset nulling), and
// flags scans with a NaN or an out-of-range strain. Bridge conversion and
// filters are specified in issue 4 and will land here.
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <cmath>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_double("scale", "", "1", -1e9, 1e9, "multiplies every strain channel (1e-6 for microstrain input)"),
    sf::param_int("zero_scans", "scans", "0", 0, 10000000,
                  "null each strain channel's offset with the mean of the first N scans (0: off)"),
    sf::param_double("range", "m/m", "0.05", 0, 1e9, "a |strain| above this flags the scan out of range"),
};

class Condition : public sf::Node {
 public:
  Condition(const sf::Params& p, const sf_robot& robot) {
    scale_ = p.num("scale");
    zero_scans_ = static_cast<uint64_t>(p.integer("zero_scans"));
    range_ = p.num("range");
    inputs_ = sf::channels::all_strains(robot);
    outputs_ = inputs_;  // conditioned strains shadow the raw ones under the same names
    offset_.assign(inputs_.size(), 0.0);
    sum_.assign(inputs_.size(), 0.0);
  }

  void start() override {
    seen_ = 0;
    std::fill(offset_.begin(), offset_.end(), 0.0);
    std::fill(sum_.begin(), sum_.end(), 0.0);
  }

  // Conditioned strains go to this stage's own columns: a recorder that fans
  // out upstream keeps reading the raw ones while this runs.
  int process(sf_block& b) override {
    uint32_t* flags = sf::flag_column(b, binding_.flag_col);
    // Offset nulling: accumulate the first zero_scans scans, then subtract.
    const uint64_t need = zero_scans_ > seen_ ? zero_scans_ - seen_ : 0;
    const uint32_t learn = static_cast<uint32_t>(std::min<uint64_t>(need, b.n));
    for (size_t k = 0; k < inputs_.size(); ++k) {
      const double* raw = sf::column(b, in_col(k));
      double* x = sf::column(b, out_col(k));
      for (uint32_t i = 0; i < b.n; ++i) x[i] = raw[i] * scale_;
      if (learn) {
        for (uint32_t i = 0; i < learn; ++i) sum_[k] += x[i];
        if (seen_ + learn == zero_scans_) offset_[k] = sum_[k] / static_cast<double>(zero_scans_);
      }
      const double off = offset_[k];
      for (uint32_t i = 0; i < b.n; ++i) {
        x[i] -= off;
        const double v = x[i];
        flags[i] |= std::isnan(v) ? SF_FLAG_NAN : (std::abs(v) > range_ ? SF_FLAG_RANGE : 0u);
      }
    }
    seen_ += learn;
    return SF_OK;
  }

 private:
  double scale_ = 1, range_ = 0.05;
  uint64_t zero_scans_ = 0, seen_ = 0;
  std::vector<double> offset_, sum_;
};

}  // namespace

STRAINFLOW_PLUGIN(Condition, SF_KIND_STAGE, "condition", "0.1", "filter",
                  "strain scaling, offset nulling and quality flags (bridge conversion and filters: issue 4)", kParams)
