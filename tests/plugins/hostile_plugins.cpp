// SPDX-License-Identifier: Apache-2.0
// The hostile plugin kit: each a shared object whose descriptor, schema or
// channel table lies in one field (HOSTILE selects which; the table in
// tests/CMakeLists.txt and tests/unit/test_hostile_plugins.cpp names
// them). Every one must be refused by the loader or the graph, naming the
// file or the plugin and the field, and never crash the host.
#include <strainflow/schema.hpp>

#include <cstring>
#include <string>
#include <vector>

#include "hostile_base.hpp"

namespace {

// io() tables that lie: counts without arrays, names that are none.
std::vector<const char*>& many(int n) {
  static std::vector<const char*> names;
  static std::vector<std::string> store;
  if (store.empty()) {
    store.reserve(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) store.push_back("c" + std::to_string(k));
    for (const auto& s : store) names.push_back(s.c_str());
  }
  return names;
}

int bad_io(sf_instance*, sf_io* out, sf_error_sink*) {
  static const char* const kIn[] = {"t"};
  static const char* const kNullName[] = {"y", nullptr};
  static const char* const kComma[] = {"a,b"};
  static const char* const kEmpty[] = {""};
  static const char* const kNewline[] = {"a\nb"};
  static const char* const kTwice[] = {"y", "y"};
  *out = sf_io{1, kIn, 0, nullptr, 0};
  switch (HOSTILE) {
    case 20:
      out->n_outputs = 3;
      break;  // outputs NULL
    case 21:
      out->n_outputs = 2, out->outputs = kNullName;
      break;
    case 22:
      out->n_outputs = 1, out->outputs = kComma;
      break;
    case 23:
      out->n_outputs = 1, out->outputs = kEmpty;
      break;
    case 24:
      out->n_outputs = 1, out->outputs = kNewline;
      break;
    case 25:
      out->n_outputs = 2, out->outputs = kTwice;
      break;
    case 26:
      out->n_inputs = 2, out->inputs = nullptr;
      break;
    case 27:
      out->n_outputs = 60000, out->outputs = many(60000).data();
      break;  // many, but sound
    case 28:
      out->n_outputs = 150000, out->outputs = many(150000).data();
      break;  // more than any graph takes
    default:
      break;
  }
  return SF_OK;
}

sf_plugin_descriptor make() {
  sf_plugin_descriptor d = sf::test::hostile_base(STRAINFLOW_HOSTILE_NAME);
  // The parameter tables each case lies with: copies of the sound one.
  static sf_param_desc p[2] = {d.params[0], d.params[0]};
  switch (HOSTILE) {
    case 1:
      d.n_params = 3, d.params = nullptr;
      break;
    case 2:
      p[0].name = nullptr, d.params = p;
      break;
    case 3:
      p[0].name = "a b", d.params = p;
      break;
    case 4:
      d.n_params = 2, d.params = p;
      break;   // "gain" twice
    case 5: {  // (an int into the enum's bytes: no such enum value exists to cast to)
      const int type = 99;
      std::memcpy(&p[0].type, &type, sizeof type);
      d.params = p;
      break;
    }
    case 6:
      p[0].default_value = "banana", d.params = p;
      break;
    case 7:
      p[0] = sf::param_int("count", "", "5", 10, 20, "a default outside its range"), d.params = p;
      break;
    case 8:
      p[0] = sf::param_enum("mode", nullptr, "a", "an enum without choices"), d.params = p;
      break;
    case 9:
      p[0] = sf::param_enum("mode", "a|b", "c", "a default not among the choices"), d.params = p;
      break;
    case 10:
      p[0].doc = nullptr, d.params = p;
      break;
    case 11:
      d.version = nullptr;
      break;
    case 12:
      d.description = nullptr;
      break;
    case 13:
      p[0].default_value = nullptr, d.params = p;
      break;  // optional, yet no default
    case 14:
      d.n_params = 1u << 30;
      break;
    case 15:
      p[0] = sf::param_bool("on", "perhaps", "a bool default that is none"), d.params = p;
      break;
    case 16:
      p[0].unit = "m\nm", d.params = p;
      break;
    case 17:
      p[0].min = 5, p[0].max = -5, p[0].default_value = "0", d.params = p;
      break;
    default:
      break;
  }
  if (HOSTILE >= 20) d.io = &bad_io;
  return d;
}

}  // namespace

extern "C" __attribute__((visibility("default"))) const sf_plugin_descriptor* sf_get_plugin_descriptor(void) {
  static const sf_plugin_descriptor d = make();
  return &d;
}
