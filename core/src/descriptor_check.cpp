// SPDX-License-Identifier: Apache-2.0
#include "descriptor_check.hpp"

#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <unordered_set>

#include "param_check.hpp"

namespace sf {

namespace {

bool is_identifier(const char* s) {
  if (!s || !((*s >= 'A' && *s <= 'Z') || (*s >= 'a' && *s <= 'z') || *s == '_')) return false;
  size_t n = 0;
  for (; s[n]; ++n)
    if (!((s[n] >= 'A' && s[n] <= 'Z') || (s[n] >= 'a' && s[n] <= 'z') || (s[n] >= '0' && s[n] <= '9') ||
          s[n] == '_') ||
        n > kMaxNameBytes)
      return false;
  return true;
}

// A string the host prints (a doc, a unit): present, and one line of text.
bool is_text(const char* s) {
  if (!s) return false;
  for (size_t n = 0; s[n]; ++n)
    if (static_cast<unsigned char>(s[n]) < 0x20 || n > 4096) return false;
  return true;
}

// A plugin's string in a message: quoted, cut at 64 bytes, control and
// non-ASCII bytes as \xNN, so a message stays one line of text.
// An enum field as the int the plugin wrote: a value outside the enum's
// range is no value C++ may load as the enum.
template <class E>
int raw(const E& e) {
  static_assert(sizeof(E) == sizeof(int));
  int v;
  std::memcpy(&v, &e, sizeof v);
  return v;
}

std::string shown(const char* s) {
  if (!s) return "NULL";
  std::string o = "'";
  for (size_t n = 0; s[n] && n < 64; ++n) {
    const auto c = static_cast<unsigned char>(s[n]);
    if (c < 0x20 || c >= 0x7F) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02X", c);
      o += b;
    } else {
      o += static_cast<char>(c);
    }
  }
  return o + "'";
}

void check_param_desc(const sf_param_desc& p, uint32_t i, const std::string& path) {
  const std::string at = path + ": parameter " + std::to_string(i);
  if (!is_identifier(p.name))
    throw LoadError(at + " is named " + shown(p.name) + ", not a name ([A-Za-z_][A-Za-z0-9_]*, at most " +
                    std::to_string(kMaxNameBytes) + " bytes)");
  const std::string name = p.name, ap = path + ": parameter '" + name + "'";
  if (name == "plugin" || name == "input")
    throw LoadError(at + " is named '" + name + "', a key every graph node already uses (plugin, input)");
  if (raw(p.type) < SF_PARAM_BOOL || raw(p.type) > SF_PARAM_MAP)
    throw LoadError(ap + " has type " + std::to_string(raw(p.type)) + ", which no ABI defines");
  if (!is_text(p.unit) || !is_text(p.doc))
    throw LoadError(ap + ": its unit and doc must be one line of text each (\"\" for none), found unit " +
                    shown(p.unit) + ", doc " + shown(p.doc));
  if (p.type == SF_PARAM_ENUM && (!is_text(p.choices) || !*p.choices))
    throw LoadError(ap + " is an enum without choices (\"a|b|c\"), found " + shown(p.choices));
  if ((p.flags & SF_PARAM_HAS_RANGE) && !(p.min <= p.max))
    throw LoadError(ap + ": its range [" + std::to_string(p.min) + ", " + std::to_string(p.max) + "] is empty");
  const bool scalar =
      p.type == SF_PARAM_BOOL || p.type == SF_PARAM_INT || p.type == SF_PARAM_DOUBLE || p.type == SF_PARAM_ENUM;
  if (!p.default_value) {
    // (A string, list or map without one is "": empty, as hosts before
    // this check gave it.)
    if (!(p.flags & SF_PARAM_REQUIRED) && scalar)
      throw LoadError(ap +
                      " has no default and is not required (SF_PARAM_REQUIRED): a graph that omits it would "
                      "hand the plugin no " +
                      param_type_name(p));
    return;
  }
  if (!is_text(p.default_value)) throw LoadError(ap + ": its default is not one line of text");
  // The default checked as a graph's value would be: of the declared type,
  // in range, one of the choices ("" is an unset string, list or map).
  if (scalar) {
    Value v;
    v.kind = Value::Kind::kScalar;
    v.text = p.default_value;
    try {
      check_param(Source{path, {}}, v, name, p);
    } catch (const ConfigError& e) {
      const std::string why = e.what();
      const size_t cut = why.find(name + ": ");
      throw LoadError(ap + ": its default " + shown(p.default_value) + " is refused by its own schema (" +
                      (cut == std::string::npos ? why : why.substr(cut + name.size() + 2)) + ")");
    }
  }
}

}  // namespace

void check_descriptor(const sf_plugin_descriptor& d, const std::string& path) {
  const std::string found = std::to_string(d.abi_major) + "." + std::to_string(d.abi_minor);
  if (!d.name || !*d.name || !d.create || !d.destroy || !d.io || !d.bind || !d.start || !d.stop)
    throw LoadError(path + ": descriptor (ABI " + found + ") lacks a name or a lifecycle function");
  if (!is_identifier(d.name)) throw LoadError(path + ": the descriptor's name " + shown(d.name) + " is not a name");
  if (!is_text(d.version) || !is_text(d.role) || !is_text(d.description))
    throw LoadError(path + ": the descriptor's version, role and description must be one line of text each, found " +
                    shown(d.version) + ", " + shown(d.role) + ", " + shown(d.description));
  const int kind = raw(d.kind);
  if (kind != SF_KIND_DRIVER && kind != SF_KIND_STAGE && kind != SF_KIND_SINK)
    throw LoadError(path + ": unknown plugin kind " + std::to_string(kind));
  if (d.kind == SF_KIND_DRIVER && !d.read) throw LoadError(path + ": driver without read()");
  if (d.kind != SF_KIND_DRIVER && !d.process) throw LoadError(path + ": stage or sink without process()");
  if (d.n_params > kMaxParams)
    throw LoadError(path + ": the descriptor declares " + std::to_string(d.n_params) + " parameters; at most " +
                    std::to_string(kMaxParams));
  if (d.n_params > 0 && !d.params)
    throw LoadError(path + ": the descriptor declares " + std::to_string(d.n_params) +
                    " parameters and no array of them (params is NULL)");
  std::unordered_set<std::string_view> names;
  for (uint32_t i = 0; i < d.n_params; ++i) {
    check_param_desc(d.params[i], i, path);
    if (!names.insert(d.params[i].name).second)
      throw LoadError(path + ": parameter '" + std::string(d.params[i].name) + "' is declared twice");
  }
}

std::string check_io_table(const sf_io& io) {
  if (io.n_inputs > kMaxChannels || io.n_outputs > kMaxChannels)
    return "lists " + std::to_string(io.n_inputs) + " inputs and " + std::to_string(io.n_outputs) +
           " outputs; at most " + std::to_string(kMaxChannels) + " each";
  if ((io.n_inputs && !io.inputs) || (io.n_outputs && !io.outputs))
    return "lists " + std::to_string(io.n_inputs) + " inputs and " + std::to_string(io.n_outputs) +
           " outputs, and no array of " + (io.n_inputs && !io.inputs ? "inputs" : "outputs") + " (NULL)";
  std::unordered_set<std::string_view> seen;
  for (uint32_t k = 0; k < io.n_inputs + io.n_outputs; ++k) {
    const bool in = k < io.n_inputs;
    const char* c = in ? io.inputs[k] : io.outputs[k - io.n_inputs];
    const std::string which = std::string(in ? "input " : "output ") + std::to_string(in ? k : k - io.n_inputs);
    if (in && c && std::string_view(c) == "*") continue;
    if (!valid_channel_name(c))
      return "names its " + which + " " + shown(c) +
             ", not a channel name (printable ASCII without spaces, quotes, backslashes, commas or '*', at most " +
             std::to_string(kMaxNameBytes) + " bytes)";
    if (!in && !seen.insert(c).second) return "lists output channel '" + std::string(c) + "' twice";
  }
  return "";
}

bool valid_channel_name(const char* c) {
  if (!c || !*c) return false;
  for (size_t n = 0; c[n]; ++n) {
    const auto x = static_cast<unsigned char>(c[n]);
    if (n >= kMaxNameBytes || x <= 0x20 || x >= 0x7F || x == ',' || x == '"' || x == '\'' || x == '\\' || x == '*')
      return false;
  }
  return true;
}

}  // namespace sf
