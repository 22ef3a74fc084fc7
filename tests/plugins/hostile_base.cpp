// SPDX-License-Identifier: Apache-2.0
// What every plugin of the hostile kit shares, compiled once: a sink that
// reads t and does nothing, and its sound descriptor, which each case
// (hostile_plugins.cpp) then falsifies in one field.
#include <strainflow/plugin.hpp>

#include "hostile_base.hpp"

namespace {

constexpr sf_param_desc kGood[] = {
    sf::param_double("gain", "", "2", -10, 10, "a parameter as it should be"),
};

class Hostile : public sf::Node {
 public:
  Hostile(const sf::Params&, const sf_robot&) { inputs_ = {"t"}; }
  int process(sf_block&) override { return SF_OK; }
};

}  // namespace

namespace sf::test {

sf_plugin_descriptor hostile_base(const char* name) {
  return sf::detail::make_descriptor<Hostile>(SF_KIND_SINK, name, "1.0", "sink", "a hostile plugin", kGood, 1);
}

}  // namespace sf::test
