// SPDX-License-Identifier: Apache-2.0
#include "param_check.hpp"

#include <strainflow/plugin.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>

namespace sf {
namespace {

const std::vector<std::string> kBoolTrue = {"true", "yes", "on", "1"};
const std::vector<std::string> kBoolFalse = {"false", "no", "off", "0"};

std::string fmt_num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

ParamValue of_kind(sf_value_kind kind) {
  ParamValue v;
  v.kind = kind;
  return v;
}

ParamValue scalar(std::string text) {
  ParamValue v;
  v.text = std::move(text);
  return v;
}

ParamValue make_list(std::vector<std::string> items) {
  ParamValue v = of_kind(SF_VALUE_LIST);
  v.list = std::move(items);
  for (const auto& s : v.list) v.text += (v.text.empty() ? "" : ",") + s;
  return v;
}

// name: scalar | {key: scalar, ...}. The text form is ABI 1.2's, one line
// per entry (abi.h, SF_PARAM_MAP_V12), so tabs and line breaks are refused.
ParamValue check_map(const Source& src, const Value& value, const std::string& path) {
  if (!value.is_map()) src.fail(value, path, "expected a map of named entries, found " + describe(value));
  auto clean = [&](const Value& n, const std::string& where) {
    if (!n.is_scalar()) src.fail(n, where, "expected a single value, found " + describe(n));
    if (n.text.find_first_of("\t\n") != std::string::npos)
      src.fail(n, where, "tabs and line breaks are not allowed here");
    return n.text;
  };
  ParamValue out = of_kind(SF_VALUE_MAP);
  for (size_t i = 0; i < value.keys.size(); ++i) {
    ParamValue::Entry e;
    e.name = value.keys[i];
    const std::string ep = path + "." + e.name;
    if (e.name.empty() || e.name.find_first_of("\t\n") != std::string::npos)
      src.fail(value.key_locs[i], ep, "an entry needs a plain name");
    const Value& body = value.items[i];
    out.text += e.name;
    if (body.is_map()) {
      e.scalar = false;
      for (size_t k = 0; k < body.keys.size(); ++k) {
        const std::string& key = body.keys[k];
        if (key.empty() || key.find_first_of("\t\n=") != std::string::npos)
          src.fail(body.key_locs[k], ep + "." + key, "a field needs a plain name");
        e.fields.emplace_back(key, clean(body.items[k], ep + "." + key));
        out.text += "\t" + key + "=" + e.fields.back().second;
      }
    } else {
      e.value = clean(body, ep);
      out.text += "\t=" + e.value;
    }
    out.text += "\n";
    out.map.push_back(std::move(e));
  }
  return out;
}

// A list of names, or one string split at commas.
ParamValue check_list(const Source& src, const Value& value, const std::string& path) {
  if (value.is_scalar()) return make_list(split_nonempty(value.text));
  if (!value.is_list()) src.fail(value, path, "expected a list of names, found " + describe(value));
  std::vector<std::string> items;
  for (const auto& e : value.items) {
    if (!e.is_scalar()) src.fail(e, path, "expected a list of names, found " + describe(e));
    items.push_back(e.text);
  }
  return make_list(std::move(items));
}

std::string range_text(const sf_param_desc& p) {
  if (!(p.flags & SF_PARAM_HAS_RANGE)) return "";
  return " in [" + fmt_num(p.min) + ", " + fmt_num(p.max) + "]" + (p.unit && *p.unit ? std::string(" ") + p.unit : "");
}

std::string check_scalar(const Source& src, const Value& value, const std::string& path, const sf_param_desc& p) {
  const std::string type = param_type_name(p);
  if (!value.is_scalar()) src.fail(value, path, "expected " + type + ", found " + describe(value));
  const std::string& text = value.text;
  const std::string range = range_text(p);
  switch (p.type) {
    case SF_PARAM_BOOL: {
      std::string l = text;
      std::transform(l.begin(), l.end(), l.begin(), ::tolower);
      if (std::find(kBoolTrue.begin(), kBoolTrue.end(), l) != kBoolTrue.end()) return "true";
      if (std::find(kBoolFalse.begin(), kBoolFalse.end(), l) != kBoolFalse.end()) return "false";
      src.fail(value, path, "expected true or false, found '" + text + "'");
    }
    case SF_PARAM_INT: {
      if ((p.flags & SF_PARAM_ALLOW_MAX) && text == "max") return text;
      long long v = 0;
      if (!parse_integer(text, v)) src.fail(value, path, "expected an integer" + range + ", found '" + text + "'");
      if ((p.flags & SF_PARAM_HAS_RANGE) && (v < p.min || v > p.max))
        src.fail(value, path, "expected an integer" + range + ", found " + text);
      return std::to_string(v);
    }
    case SF_PARAM_DOUBLE: {
      if ((p.flags & SF_PARAM_ALLOW_MAX) && text == "max") return text;
      double v = 0;
      if (!parse_number(text, v))
        src.fail(value, path,
                 "expected a number" + range + ((p.flags & SF_PARAM_ALLOW_MAX) ? " or 'max'" : "") + ", found '" +
                     text + "'");
      if ((p.flags & SF_PARAM_HAS_RANGE) && (v < p.min || v > p.max))
        src.fail(value, path, "expected a number" + range + ", found " + text);
      return fmt_num(v);
    }
    case SF_PARAM_STRING:
      return text;
    case SF_PARAM_ENUM: {
      const std::vector<std::string> choices = split_keep_empty(p.choices ? p.choices : "", '|');
      if (std::find(choices.begin(), choices.end(), text) == choices.end()) {
        const std::string near = nearest(text, choices);
        src.fail(value, path,
                 "expected one of " + std::string(p.choices ? p.choices : "") + ", found '" + text + "'" +
                     (near.empty() ? "" : " (did you mean '" + near + "'?)"));
      }
      return text;
    }
    default:
      break;
  }
  src.fail(value, path, "parameter has an unknown type in the plugin's schema");
}

}  // namespace

ParamValue check_param(const Source& src, const Value& value, const std::string& path, const sf_param_desc& p) {
  if (is_map_param(p)) {
    ParamValue v = check_map(src, value, path);
    if (p.type == SF_PARAM_STRING) v.kind = SF_VALUE_SCALAR;  // ABI 1.2: the text is all it gets
    return v;
  }
  if (p.type == SF_PARAM_LIST) return check_list(src, value, path);
  // ABI 1.0-1.2 lists: a string parameter given a list gets it comma-joined.
  if (value.is_list() && p.type == SF_PARAM_STRING) {
    ParamValue v = check_list(src, value, path);
    v.kind = SF_VALUE_SCALAR;
    v.list.clear();
    return v;
  }
  return scalar(check_scalar(src, value, path, p));
}

ParamValue default_param(const sf_param_desc& p) {
  const std::string def = p.default_value ? p.default_value : "";
  if (p.type == SF_PARAM_LIST) return make_list(split_nonempty(def));
  if (p.type == SF_PARAM_MAP) return of_kind(SF_VALUE_MAP);
  return scalar(def);
}

void set_typed(ParamValue& v, const sf_param_desc& p) {
  v.flags = 0;
  if (v.kind != SF_VALUE_SCALAR) return;
  const std::string& t = v.text;
  if ((p.flags & SF_PARAM_ALLOW_MAX) && t == "max") {
    v.flags = SF_TYPED_MAX;
    return;
  }
  if (p.type == SF_PARAM_BOOL) {
    // The words check_scalar accepts, as they are (Params::flag does not fold case).
    const auto is = [&](const std::vector<std::string>& words) {
      return std::find(words.begin(), words.end(), t) != words.end();
    };
    if (is(kBoolTrue)) v.flags = SF_TYPED_BOOL, v.integer = 1;
    if (is(kBoolFalse)) v.flags = SF_TYPED_BOOL, v.integer = 0;
    return;
  }
  if (p.type != SF_PARAM_INT && p.type != SF_PARAM_DOUBLE) return;
  // Whole-string strtod and strtoll, as Params::num and Params::integer.
  char* end = nullptr;
  const double d = std::strtod(t.c_str(), &end);
  if (end != t.c_str() && *end == '\0') v.flags |= SF_TYPED_NUMBER, v.number = d;
  errno = 0;
  const long long i = std::strtoll(t.c_str(), &end, 10);
  if (end != t.c_str() && *end == '\0' && errno != ERANGE) v.flags |= SF_TYPED_INTEGER, v.integer = i;
}

}  // namespace sf
