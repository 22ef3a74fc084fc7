// SPDX-License-Identifier: Apache-2.0
// The DDS parameters the dds sink and the dds driver share.
#pragma once

#include <strainflow/plugin.hpp>

#include "dds_common.hpp"

#define STRAINFLOW_DDS_PARAMS(DEFAULT_PROFILE)                                                             \
  sf::param_int("robot_id", "", "0", 0, 4294967295.0, "the robot's id: the key of every sample"),          \
      sf::param_int("domain", "", "0", 0, 230, "DDS domain id"),                                           \
      sf::param_string("partition", "", "DDS partition (empty: the default partition)"),                   \
      sf::param_enum("profile", "sensor|reliable", DEFAULT_PROFILE,                                        \
                     "sensor: best effort, keep last; reliable: reliable, keep all (lossless)"),           \
      sf::param_enum("reliability", "default|best_effort|reliable", "default", "overrides the profile's"), \
      sf::param_enum("durability", "volatile|transient_local", "volatile",                                 \
                     "transient_local: late joiners get the history"),                                     \
      sf::param_int("depth", "samples", "0", 0, 1000000,                                                   \
                    "history depth (0: the profile's: 16 for sensor, all for reliable)"),                  \
      sf::param_double("deadline_ms", "ms", "0", 0, 3.6e6, "deadline QoS (0: none)")

namespace sf::dds {
inline std::string partition_from(const sf::Params& p) {
  const std::string part = p.str("partition");
  if (const std::string why = bad_partition(part); !why.empty()) throw sf::ParamError("partition", why);
  return part;
}
inline QosSpec qos_from(const sf::Params& p) {
  QosSpec q;
  q.profile = p.str("profile");
  q.reliability = p.str("reliability");
  q.durability = p.str("durability");
  q.depth = p.integer("depth");
  q.deadline_ms = p.num("deadline_ms");
  return q;
}
}  // namespace sf::dds
