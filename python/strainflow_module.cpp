// SPDX-License-Identifier: Apache-2.0
// The strainflow Python module (pybind11): recordings as numpy arrays, a
// graph's stages run over numpy arrays in process (the same plugin .so
// files, loaded and checked the same way as strainflow run does), and the
// plugins' schemas.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <strainflow/version.h>
#include <strainflow/open_scans.hpp>
#include <strainflow/testing/harness.hpp>

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "core/src/files.hpp"
#include "core/src/loader.hpp"
#include "model/src/robot_files.hpp"

namespace py = pybind11;

namespace {

// strainflow.Error: every refusal of strainflow's, with the CLI's message.
// Made once, when the module is imported (under the GIL), and never changed.
PyObject* error_type() {
  // (Non-const PyObject: the C API takes it so. The pointer never changes.)
  static PyObject* const type =  // NOLINT(cppcoreguidelines-avoid-non-const-global-variables)
      PyErr_NewExceptionWithDoc("strainflow.Error",
                                "A refusal of strainflow's: a bad graph, robot or recording, with the message "
                                "strainflow's command line gives (file, line, key).",
                                PyExc_RuntimeError, nullptr);
  return type;
}

[[noreturn]] void raise(PyObject* type, const std::string& msg) {
  // (Decoded with replacement: a message may quote bytes of a damaged file.)
  PyObject* m = PyUnicode_DecodeUTF8(msg.data(), static_cast<Py_ssize_t>(msg.size()), "replace");
  if (m) {
    PyErr_SetObject(type, m);
    Py_DECREF(m);
  }
  throw py::error_already_set();
}

template <class F>
auto guarded(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const py::error_already_set&) {
    throw;
  } catch (const py::builtin_exception&) {
    throw;
  } catch (const std::exception& e) {
    raise(error_type(), e.what());
  }
}

void must_exist(const std::string& path, const char* what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    raise(PyExc_FileNotFoundError, std::string(what) + " '" + path + "' does not exist");
}

// A file's text as str: bytes that are not UTF-8 (a crafted or damaged
// header) become U+FFFD rather than a UnicodeDecodeError.
py::str text(const std::string& s) {
  PyObject* o = PyUnicode_DecodeUTF8(s.data(), static_cast<Py_ssize_t>(s.size()), "replace");
  if (!o) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(o);
}
py::list texts(const std::vector<std::string>& v) {
  py::list out;
  for (const auto& s : v) out.append(text(s));
  return out;
}

template <class T>
py::array_t<T> to_array(std::vector<T>&& v) {
  auto* heap = new std::vector<T>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>({static_cast<py::ssize_t>(heap->size())}, {static_cast<py::ssize_t>(sizeof(T))}, heap->data(),
                        owner);
}

py::array_t<double> to_matrix(std::vector<double>&& v, size_t rows, size_t cols) {
  auto* heap = new std::vector<double>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>(
      {static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)},
      {static_cast<py::ssize_t>(cols * sizeof(double)), static_cast<py::ssize_t>(sizeof(double))}, heap->data(), owner);
}

// Ctrl-C while the GIL is released: Python's handler only sets a flag, so
// the loop asks between blocks, at most every 20 ms. True once a signal's
// handler raised (KeyboardInterrupt is then set, for the caller to throw).
class Interrupts {
 public:
  bool raised() {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(20)) return false;
    last_ = now;
    py::gil_scoped_acquire gil;
    return PyErr_CheckSignals() != 0;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

py::dict read_scans(const std::string& path, bool salvage, bool allow_truncated) {
  must_exist(path, "recording");
  return guarded([&] {
    std::unique_ptr<sf::rec::BlockSource> src = sf::open_scans(path, salvage);
    const sf::rec::Header& h = src->header();
    const size_t k = h.channels.size();
    std::vector<uint64_t> seq;
    std::vector<int64_t> t_ns;
    std::vector<uint32_t> flags;
    std::vector<double> data;
    sf::rec::BlockData b;
    sf::rec::ReadStatus st = sf::rec::ReadStatus::kEnd;
    bool interrupted = false;
    {
      py::gil_scoped_release nogil;
      Interrupts interrupts;
      while (!(interrupted = interrupts.raised()) && (st = src->next(b)) == sf::rec::ReadStatus::kBlock) {
        if (b.channels != k)
          throw std::runtime_error(path + ": a block of " + std::to_string(b.channels) + " channels, the header has " +
                                   std::to_string(k));
        seq.insert(seq.end(), b.seq.begin(), b.seq.end());
        t_ns.insert(t_ns.end(), b.t_ns.begin(), b.t_ns.end());
        flags.insert(flags.end(), b.flags.begin(), b.flags.end());
        data.insert(data.end(), b.samples.begin(), b.samples.end());
      }
    }
    if (interrupted) throw py::error_already_set();  // KeyboardInterrupt
    if (st == sf::rec::ReadStatus::kTruncated && !allow_truncated)
      throw std::runtime_error(src->truncation() +
                               " (read(..., allow_truncated=True) returns the scans before the cut)");
    py::list gaps;
    for (size_t i = 1; i < seq.size(); ++i)
      if (seq[i] > seq[i - 1] + 1) gaps.append(py::make_tuple(seq[i - 1], seq[i] - seq[i - 1] - 1));
    const size_t n = seq.size();
    py::dict d;
    d["channels"] = texts(h.channels);
    d["units"] = texts(h.units);
    d["data"] = to_matrix(std::move(data), n, k);
    d["seq"] = to_array(std::move(seq));
    d["t_ns"] = to_array(std::move(t_ns));
    d["flags"] = to_array(std::move(flags));
    d["calibration"] = text(h.calibration);
    d["robot"] = text(h.robot);
    d["graph"] = text(h.graph);
    d["gaps"] = gaps;
    d["damage"] = texts(src->damage());
    d["truncated"] =
        st == sf::rec::ReadStatus::kTruncated ? py::object(text(src->truncation())) : py::object(py::none());
    return d;
  });
}

std::vector<std::string> overrides_of(const py::object& set) {
  std::vector<std::string> out;
  if (set.is_none()) return out;
  if (!py::isinstance<py::dict>(set)) raise(PyExc_TypeError, "set: expected a dict of KEY: VALUE, as --set KEY=VALUE");
  for (auto kv : set.cast<py::dict>()) {
    const std::string key = py::str(kv.first);
    std::string value;
    if (py::isinstance<py::bool_>(kv.second))
      value = kv.second.cast<bool>() ? "true" : "false";
    else
      value = py::str(kv.second);
    out.push_back(key + "=" + value);
  }
  return out;
}

// scans[key], when given (not absent, not None): n whole numbers in T's
// range into `out`, from an integer array, or from a float one whose every
// value is whole and in range. Anything else (strings, objects, NaN,
// fractions, values out of range, the wrong length) is refused naming the
// key and the first bad value; false when the key is absent.
template <class T>
bool whole_numbers(const py::dict& scans, const char* key, size_t n, std::vector<T>& out) {
  static_assert(std::is_same_v<T, uint64_t> || std::is_same_v<T, int64_t>);
  constexpr bool is_unsigned = std::is_unsigned_v<T>;
  if (!scans.contains(key) || scans[key].is_none()) return false;
  const std::string what = std::string("scans['") + key + "']";
  py::object obj = scans[key];
  if (!py::isinstance<py::array>(obj)) obj = py::module_::import("numpy").attr("asarray")(obj);
  py::array a = obj.cast<py::array>();
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u' && kind != 'f')
    raise(PyExc_TypeError, what + ": expected whole numbers, found dtype " + std::string(py::str(a.dtype())));
  if (a.ndim() != 1 || static_cast<size_t>(a.shape(0)) != n)
    raise(PyExc_ValueError, what + ": expected " + std::to_string(n) + " values, one per scan");
  auto bad = [&](size_t i, const std::string& v) {
    raise(PyExc_ValueError, what + "[" + std::to_string(i) + "] = " + v + ": not a whole number in [" +
                                (is_unsigned ? "0, 2^64-1" : "-2^63, 2^63-1") + "]");
  };
  // Read through numpy's conversion to the widest type of the kind, then
  // checked here: nothing is wrapped, truncated or clamped.
  auto read = [&](auto tag) {
    using W = decltype(tag);
    auto w = py::array_t<W, py::array::c_style | py::array::forcecast>::ensure(a);
    if (!w) raise(PyExc_TypeError, what + ": cannot be read as numbers");
    return w;
  };
  if (kind == 'f') {
    const auto f = read(double{});
    const double lo = is_unsigned ? 0.0 : -9223372036854775808.0,
                 hi = is_unsigned ? 18446744073709551616.0 : 9223372036854775808.0;
    for (size_t i = 0; i < n; ++i) {
      const double x = f.data()[i];
      if (!(x >= lo && x < hi) || x != std::trunc(x)) bad(i, std::string(py::str(py::float_(x))));
      out[i] = static_cast<T>(x);
    }
  } else if (kind == 'u') {
    const auto u = read(uint64_t{});
    for (size_t i = 0; i < n; ++i) {
      if (u.data()[i] > static_cast<uint64_t>(std::numeric_limits<T>::max())) bad(i, std::to_string(u.data()[i]));
      out[i] = static_cast<T>(u.data()[i]);
    }
  } else {
    const auto v = read(int64_t{});
    for (size_t i = 0; i < n; ++i) {
      if (is_unsigned && v.data()[i] < 0) bad(i, std::to_string(v.data()[i]));
      out[i] = static_cast<T>(v.data()[i]);
    }
  }
  return true;
}

py::dict run_graph(const std::string& graph, const py::dict& scans, const py::object& set) {
  must_exist(graph, "graph file");
  const std::vector<std::string> sets = overrides_of(set);
  for (const char* k : {"channels", "data"})
    if (!scans.contains(k))
      raise(PyExc_ValueError, std::string("scans: needs '") + k + "' (as strainflow.read returns)");
  std::vector<std::string> channels;
  try {
    channels = scans["channels"].cast<std::vector<std::string>>();
  } catch (const py::cast_error&) {
    raise(PyExc_TypeError, "scans['channels']: expected a list of channel names (str)");
  }
  py::object data_obj = scans["data"];
  if (!py::isinstance<py::array>(data_obj)) raise(PyExc_TypeError, "scans['data']: expected a numpy array");
  py::array data_any = data_obj.cast<py::array>();
  if (data_any.dtype().kind() != 'f' || data_any.itemsize() != 8)
    raise(PyExc_TypeError, "scans['data']: expected float64, found " + std::string(py::str(data_any.dtype())));
  if (data_any.ndim() != 2 || static_cast<size_t>(data_any.shape(1)) != channels.size())
    raise(PyExc_ValueError, "scans['data']: expected shape (n, " + std::to_string(channels.size()) + ") for its " +
                                std::to_string(channels.size()) + " channels, found " +
                                std::string(py::str(py::tuple(py::cast(
                                    std::vector<py::ssize_t>(data_any.shape(), data_any.shape() + data_any.ndim()))))));
  auto data = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(data_any);
  if (!data) raise(PyExc_TypeError, "scans['data']: cannot be read as a float64 array");
  const size_t n = static_cast<size_t>(data.shape(0)), k = channels.size();
  std::vector<uint64_t> seq(n);
  std::vector<int64_t> t_ns(n);
  if (!whole_numbers(scans, "seq", n, seq))
    for (size_t i = 0; i < n; ++i) seq[i] = i;
  if (!whole_numbers(scans, "t_ns", n, t_ns))
    for (size_t i = 0; i < n; ++i) t_ns[i] = static_cast<int64_t>(i) * 1'000'000;
  return guarded([&] {
    const sf::GraphDesc desc = sf::parse_graph(sf::read_config_file(graph, "graph file"), graph, sets);
    const sf::GraphPlan plan = sf::resolve_graph(desc);
    sf::testing::Harness h(plan.robot_file, plan.block_size, plan.plugin_path);
    h.source(channels);
    const std::vector<std::string> stages = h.add_graph_stages(graph, sets);
    std::vector<std::string> outs;
    for (size_t s = 0; s < stages.size(); ++s)
      for (const auto& c : h.outputs(s)) outs.push_back(c);
    std::vector<double> out(n * outs.size());
    std::vector<uint32_t> flags(n);
    bool interrupted = false;
    {
      py::gil_scoped_release nogil;
      h.start();
      const double* in = data.data();
      std::vector<double*> in_cols;
      for (const auto& c : channels) in_cols.push_back(h.input(c));
      const uint32_t bs = plan.block_size;
      Interrupts interrupts;
      for (size_t at = 0; at < n && !(interrupted = interrupts.raised()); at += bs) {
        const uint32_t m = static_cast<uint32_t>(std::min<size_t>(bs, n - at));
        h.set_scans(m);
        sf_block& blk = h.block();
        for (uint32_t i = 0; i < m; ++i) {
          blk.seq[i] = seq[at + i];
          blk.t_ns[i] = t_ns[at + i];
        }
        for (size_t c = 0; c < k; ++c)
          for (uint32_t i = 0; i < m; ++i) in_cols[c][i] = in[(at + i) * k + c];
        if (h.push() < 0) throw std::runtime_error(h.error());
        for (size_t c = 0; c < outs.size(); ++c) {
          const double* col = h.column(outs[c]);
          for (uint32_t i = 0; i < m; ++i) out[(at + i) * outs.size() + c] = col[i];
        }
        for (uint32_t i = 0; i < m; ++i) flags[at + i] = h.flags(i);
      }
      h.stop();
    }
    if (interrupted) throw py::error_already_set();  // KeyboardInterrupt, set by its handler
    py::dict d;
    d["channels"] = outs;
    d["stages"] = stages;
    d["data"] = to_matrix(std::move(out), n, outs.size());
    d["seq"] = to_array(std::move(seq));
    d["flags"] = to_array(std::move(flags));
    return d;
  });
}

py::dict describe(const sf::PluginLibrary& lib) {
  const sf_plugin_descriptor& d = lib.desc();
  py::dict o;
  o["name"] = d.name;
  o["kind"] = sf::kind_name(d.kind);
  o["role"] = d.role ? d.role : "";
  o["version"] = d.version ? d.version : "";
  o["description"] = d.description ? d.description : "";
  o["file"] = lib.path();
  o["abi"] = std::to_string(d.abi_major) + "." + std::to_string(d.abi_minor);
  py::list params;
  for (uint32_t i = 0; i < d.n_params; ++i) {
    const sf_param_desc& p = d.params[i];
    py::dict q;
    q["name"] = p.name;
    q["type"] = sf::param_type_name(p);
    q["unit"] = p.unit ? p.unit : "";
    q["default"] = p.default_value ? py::object(py::str(p.default_value)) : py::object(py::none());
    q["required"] = (p.flags & SF_PARAM_REQUIRED) != 0 || !p.default_value;
    q["range"] = (p.flags & SF_PARAM_HAS_RANGE) ? py::object(py::make_tuple(p.min, p.max)) : py::object(py::none());
    q["doc"] = p.doc ? p.doc : "";
    params.append(q);
  }
  o["params"] = params;
  return o;
}

}  // namespace

PYBIND11_MODULE(strainflow, m) {
  m.doc() =
      "strainflow: recordings as numpy arrays, a graph's stages over numpy arrays (the same plugins as "
      "strainflow run, the same numbers to the last bit), and the plugins' schemas.";
  m.attr("__version__") = STRAINFLOW_VERSION_STRING;
  if (!error_type()) throw py::error_already_set();
  m.attr("Error") = py::handle(error_type());
  m.def("read", &read_scans, py::arg("path"), py::arg("salvage") = false, py::arg("allow_truncated") = false,
        R"(Reads the scans of a recording: .sfrec, .mcap, .h5 (by content) or a Scan CSV (.csv).

Returns a dict: channels (names), units, data (float64, scans x channels),
seq (uint64), t_ns (int64, acquisition time), flags (uint32), calibration,
robot and graph (texts), gaps (list of (seq before, scans missing)), damage
(salvage reports), truncated (where a cut file ends, or None).
salvage: skip damaged .sfrec blocks (reported in damage) instead of raising.
allow_truncated: return the scans of a cut file (a crash, a kill) up to the
cut, saying where in truncated, instead of raising.
Raises FileNotFoundError, or strainflow.Error naming what is wrong.)");
  m.def("run", &run_graph, py::arg("graph"), py::arg("scans"), py::arg("set") = py::none(),
        R"(Runs a graph's stages over scans in memory: no files, no threads.

graph: a graph file; its driver is replaced by `scans`, its sinks are left
out, its stages (one chain) run in order on blocks of its block_size, with
the same plugin .so files and parameter checks as strainflow run.
scans: a dict with channels and data (float64, scans x channels), and
optionally seq and t_ns, as read() returns.
set: {KEY: VALUE} as --set KEY=VALUE.
Returns a dict: channels (every stage's outputs), stages, data (float64,
scans x channels), seq, flags. Raises ValueError or TypeError for arrays of
the wrong shape or dtype, strainflow.Error with the CLI's message for a bad
graph.)");
  m.def(
      "plugins",
      [] {
        return guarded([] {
          sf::PluginRegistry reg;
          py::list out;
          for (const auto& f : reg.discover()) {
            if (f.lib) {
              out.append(describe(*f.lib));
            } else {
              py::dict bad;
              bad["file"] = f.file;
              bad["error"] = f.error;
              out.append(bad);
            }
          }
          return out;
        });
      },
      "Every plugin on the search path, as strainflow plugins lists them: name, kind, role, version, description, "
      "file, abi and params (each name, type, unit, default, required, range, doc); a plugin that failed to load "
      "appears as {file, error}.");
  m.def(
      "plugin",
      [](const std::string& name) {
        return guarded([&] {
          sf::PluginRegistry reg;
          return describe(*reg.find(name));
        });
      },
      py::arg("name"), "One plugin's description and parameter schema, as strainflow plugins NAME prints it.");
}
