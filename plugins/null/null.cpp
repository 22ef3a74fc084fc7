// SPDX-License-Identifier: Apache-2.0
// null sink: consumes blocks and keeps nothing. For throughput runs; the
// engine still counts scans, gaps, drops and latency for it like any sink.
#include <strainflow/plugin.hpp>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_list("require", "", "channels the input must carry (comma-separated), checked at validation"),
};

class Null : public sf::Node {
 public:
  Null(const sf::Params& p, const sf_robot&) { inputs_ = p.list("require"); }
  int process(sf_block&) override { return SF_OK; }
};

}  // namespace

STRAINFLOW_PLUGIN(Null, SF_KIND_SINK, "null", "1.0", "sink", "discards every block (throughput runs)", kParams)
