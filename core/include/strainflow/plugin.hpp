// SPDX-License-Identifier: Apache-2.0
// strainflow plugin SDK: a plugin is one class plus STRAINFLOW_PLUGIN(...).
//
// The class derives from sf::Node and overrides what its kind needs
// (read() for drivers, process() for stages and sinks). Its constructor takes
// (const sf::Params&, const sf_robot&) and may throw: the message reaches the
// user through the loader. The trampolines below catch every exception, so
// none crosses the C boundary of abi.h. The SDK's other headers, each one
// concern, come with this one: params.hpp (sf::Params), node.hpp
// (sf::Node), schema.hpp (schema entries), block.hpp (columns, run
// statistics), clock.hpp (the acquisition clock).
#pragma once

#include <strainflow/abi.h>
#include <strainflow/block.hpp>
#include <strainflow/clock.hpp>
#include <strainflow/node.hpp>
#include <strainflow/params.hpp>
#include <strainflow/schema.hpp>

// (What plugins built against the single header had from it.)
#include <time.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace sf {

namespace detail {

inline void write_error(sf_error_sink* err, const char* msg) {
  if (err && err->buf && err->size) std::snprintf(err->buf, err->size, "%s", msg);
}

inline Node* self(sf_instance* p) { return reinterpret_cast<Node*>(p); }

// Runs f, turning any exception into SF_ERROR plus a message.
template <class F>
int guarded(sf_error_sink* err, F&& f) {
  try {
    return f();
  } catch (const std::exception& e) {
    write_error(err, e.what());
  } catch (...) {
    write_error(err, "unknown exception");
  }
  return SF_ERROR;
}

inline int hot_status(Node* n, int rc, sf_error_sink* err) {
  if (rc < 0) write_error(err, n->last_error().c_str());
  return rc;
}

template <class T>
struct Trampolines {
  // Constructs T; a ParamError's key goes into err->key where the host
  // gives room for it (create_values), else in front of the message.
  static sf_instance* construct(const Params& p, const sf_robot* robot, sf_error_sink* err, bool key_field) {
    try {
      Node* node = new T(p, *robot);
      return reinterpret_cast<sf_instance*>(node);
    } catch (const ParamError& e) {
      if (key_field && err && err->key && err->key_size) {
        std::snprintf(err->key, err->key_size, "%s", e.key().c_str());
        write_error(err, e.what());
      } else {
        write_error(err, (e.key() + ": " + e.what()).c_str());
      }
    } catch (const std::exception& e) {
      write_error(err, e.what());
    } catch (...) {
      write_error(err, "unknown exception in create");
    }
    return nullptr;
  }
  static sf_instance* create(const sf_kv* kv, uint32_t n, const sf_robot* robot, sf_error_sink* err) {
    return construct(Params(kv, n), robot, err, false);
  }
  static sf_instance* create_values(const sf_kv* kv, const sf_value* v, uint32_t n, const sf_robot* robot,
                                    sf_error_sink* err) {
    return construct(Params(kv, v, n), robot, err, true);
  }
  static sf_instance* create_typed(const sf_param* p, uint32_t n, const sf_robot* robot, sf_error_sink* err) {
    return construct(Params(p, n), robot, err, true);
  }
  static void destroy(sf_instance* p) {
    try {
      delete self(p);
    } catch (...) {
    }
  }
  static int io(sf_instance* p, sf_io* out, sf_error_sink* err) {
    return guarded(err, [&] {
      *out = self(p)->io_table();
      return SF_OK;
    });
  }
  static int bind(sf_instance* p, const sf_binding* b, sf_error_sink* err) {
    return guarded(err, [&] {
      self(p)->bind(*b);
      return SF_OK;
    });
  }
  static int start(sf_instance* p, sf_error_sink* err) {
    return guarded(err, [&] {
      self(p)->start();
      return SF_OK;
    });
  }
  static int stop(sf_instance* p, sf_error_sink* err) {
    return guarded(err, [&] {
      self(p)->stop();
      return SF_OK;
    });
  }
  static int read(sf_instance* p, sf_block* b, uint32_t max, int64_t timeout_ns, sf_error_sink* err) {
    return guarded(err, [&] { return hot_status(self(p), self(p)->read(*b, max, timeout_ns), err); });
  }
  static int process(sf_instance* p, sf_block* b, sf_error_sink* err) {
    return guarded(err, [&] { return hot_status(self(p), self(p)->process(*b), err); });
  }
  static uint32_t counters(sf_instance* p, const char** names, double* values, uint32_t max) {
    return self(p)->counters(names, values, max);
  }
  static int flush(sf_instance* p, sf_error_sink* err) {
    return guarded(err, [&] {
      self(p)->flush();
      return SF_OK;
    });
  }
};

// A plugin class may declare scheduling hints (sf_plugin_descriptor.hints):
//   static constexpr const char* kHints = "io";
template <class T>
constexpr const char* hints_of() {
  if constexpr (requires { T::kHints; })
    return T::kHints;
  else
    return nullptr;
}

template <class T>
constexpr sf_plugin_descriptor make_descriptor(sf_kind kind, const char* name, const char* version, const char* role,
                                               const char* description, const sf_param_desc* params,
                                               uint32_t n_params) {
  return sf_plugin_descriptor{SF_ABI_MAJOR,
                              SF_ABI_MINOR,
                              static_cast<uint32_t>(sizeof(sf_plugin_descriptor)),
                              kind,
                              name,
                              version,
                              role,
                              description,
                              params,
                              n_params,
                              &Trampolines<T>::create,
                              &Trampolines<T>::destroy,
                              &Trampolines<T>::io,
                              &Trampolines<T>::bind,
                              &Trampolines<T>::start,
                              &Trampolines<T>::stop,
                              &Trampolines<T>::read,
                              &Trampolines<T>::process,
                              &Trampolines<T>::flush,
                              &Trampolines<T>::create_values,
                              hints_of<T>(),
                              &Trampolines<T>::create_typed,
                              &Trampolines<T>::counters,
                              {}};
}

}  // namespace detail
}  // namespace sf

#define STRAINFLOW_PLUGIN_EXPORT extern "C" __attribute__((visibility("default")))

// Declares the plugin. PARAMS is a static array of sf_param_desc.
#define STRAINFLOW_PLUGIN(CLASS, KIND, NAME, VERSION, ROLE, DESCRIPTION, PARAMS)                                      \
  STRAINFLOW_PLUGIN_EXPORT const sf_plugin_descriptor* sf_get_plugin_descriptor(void) {                               \
    static const sf_plugin_descriptor d = ::sf::detail::make_descriptor<CLASS>(                                       \
        KIND, NAME, VERSION, ROLE, DESCRIPTION, PARAMS, static_cast<uint32_t>(sizeof(PARAMS) / sizeof((PARAMS)[0]))); \
    return &d;                                                                                                        \
  }

// The same, for a plugin without parameters.
#define STRAINFLOW_PLUGIN_NO_PARAMS(CLASS, KIND, NAME, VERSION, ROLE, DESCRIPTION)                \
  STRAINFLOW_PLUGIN_EXPORT const sf_plugin_descriptor* sf_get_plugin_descriptor(void) {           \
    static const sf_plugin_descriptor d =                                                         \
        ::sf::detail::make_descriptor<CLASS>(KIND, NAME, VERSION, ROLE, DESCRIPTION, nullptr, 0); \
    return &d;                                                                                    \
  }
