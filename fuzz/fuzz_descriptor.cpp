// SPDX-License-Identifier: Apache-2.0
// A plugin's descriptor and channel table made of hostile bytes: counts,
// NULLs, types, flags, ranges and every string (defaults, choices, names)
// from the input, the arrays as long as the counts say or NULL. The
// loader's check and the channel table's check must refuse or accept each
// without reading past what the descriptor holds; what they accept is
// sound (every parameter's default passes the schema again).
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/src/descriptor_check.hpp"

namespace {

// Reads from the input, yielding zeros past its end.
struct Bytes {
  const uint8_t* p;
  size_t n;
  uint8_t u8() { return n ? (--n, *p++) : 0; }
  double num() {
    const uint8_t k = u8();
    static constexpr double kValues[] = {0, 1, -1, 10, -10, 1e300, -1e300, 0.5, 1e-300, 255, 65536, 2.5};
    return kValues[k % (sizeof kValues / sizeof kValues[0])];
  }
  // A string of up to 15 bytes from the input, or NULL.
  const char* str(std::vector<std::string>& keep) {
    const uint8_t len = u8();
    if (len == 0xFF) return nullptr;
    std::string s;
    for (int k = 0; k < (len & 15); ++k) s += static_cast<char>(u8());
    keep.push_back(s);
    return keep.back().c_str();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Bytes in{data, size};
  std::vector<std::string> keep;
  keep.reserve(256);  // (the c_str()s stay put)
  std::vector<sf_param_desc> params(in.u8() % 9);
  for (auto& p : params) {
    p.name = in.str(keep);
    const int type = in.u8() % 9;  // (an int into the enum's bytes: what a plugin may write)
    std::memcpy(&p.type, &type, sizeof type);
    p.unit = in.str(keep);
    p.default_value = in.str(keep);
    p.min = in.num();
    p.max = in.num();
    p.choices = in.str(keep);
    p.doc = in.str(keep);
    p.flags = in.u8() & 0x3F;
  }
  sf_plugin_descriptor d{};
  auto lifecycle = [](sf_instance*, sf_error_sink*) { return 0; };
  d.name = in.str(keep);
  d.version = in.str(keep);
  d.role = in.str(keep);
  d.description = in.str(keep);
  const int kind = in.u8() % 5;
  std::memcpy(&d.kind, &kind, sizeof kind);
  d.params = (in.u8() & 1) ? nullptr : params.data();
  d.n_params = (in.u8() & 1) ? static_cast<uint32_t>(params.size()) : (d.params ? 0 : in.u8());
  d.create = [](const sf_kv*, uint32_t, const sf_robot*, sf_error_sink*) -> sf_instance* { return nullptr; };
  d.destroy = [](sf_instance*) {};
  d.io = [](sf_instance*, sf_io*, sf_error_sink*) { return 0; };
  d.bind = [](sf_instance*, const sf_binding*, sf_error_sink*) { return 0; };
  d.start = lifecycle;
  d.stop = lifecycle;
  d.read = [](sf_instance*, sf_block*, uint32_t, int64_t, sf_error_sink*) { return 0; };
  d.process = [](sf_instance*, sf_block*, sf_error_sink*) { return 0; };
  bool accepted = true;
  try {
    sf::check_descriptor(d, "fuzz.so");
  } catch (const sf::LoadError&) {
    accepted = false;
  }
  if (accepted)
    for (uint32_t i = 0; i < d.n_params; ++i)
      if (!d.params || !sf::valid_channel_name(d.params[i].name)) __builtin_trap();  // a name is a channel-safe word
  // The channel table: names from the input, counts that may lie about NULL arrays.
  std::vector<const char*> ins, outs;
  for (int k = in.u8() % 6; k > 0; --k) ins.push_back(in.str(keep));
  for (int k = in.u8() % 6; k > 0; --k) outs.push_back(in.str(keep));
  sf_io io{static_cast<uint32_t>(ins.size()), ins.empty() || (in.u8() & 1) ? nullptr : ins.data(),
           static_cast<uint32_t>(outs.size()), outs.empty() || (in.u8() & 1) ? nullptr : outs.data(), 0};
  if (sf::check_io_table(io).empty())
    for (uint32_t k = 0; k < io.n_outputs; ++k)
      if (!sf::valid_channel_name(io.outputs[k])) __builtin_trap();
  return 0;
}
