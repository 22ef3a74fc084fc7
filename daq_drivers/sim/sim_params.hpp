// SPDX-License-Identifier: Apache-2.0
// What both simulators (sim, sim_arm) read the same way from their
// parameters.
#pragma once

#include <strainflow/params.hpp>

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace sf::sim {

// The numbers of one `poses` entry ("0.1 -0.2 5"): each word a finite
// number, else refused at `key` ("poses.K", so the host reports it at the
// item's line), naming the word.
inline std::vector<double> pose_numbers(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::vector<double> v;
  std::string word;
  while (in >> word) {
    char* end = nullptr;
    const double x = std::strtod(word.c_str(), &end);
    if (*end || !std::isfinite(x)) throw sf::ParamError(key, "'" + word + "' is not a number");
    v.push_back(x);
  }
  return v;
}

// A map entry's number (gage_gain.l2_s1_g1: 1.03, joints.elbow: 0.4),
// else refused at `key` naming what it found; `what`: what it must be.
inline double map_number(const sf::MapEntry& e, const std::string& key, const std::string& what = "a number") {
  const std::string* v = e.find("");
  char* end = nullptr;
  const double x = v ? std::strtod(v->c_str(), &end) : 0;
  if (!v || v->empty() || *end || !std::isfinite(x))
    throw sf::ParamError(key, "expected " + what + ", found '" + (v ? *v : std::string("a map")) + "'");
  return x;
}

}  // namespace sf::sim
