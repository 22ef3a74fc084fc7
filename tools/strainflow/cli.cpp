// SPDX-License-Identifier: Apache-2.0
#include "cli.hpp"

#include <strainflow/abi.h>
#include <strainflow/version.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "cmd_calibrate.hpp"
#include "convert.hpp"
#include "core/src/value.hpp"
#include "dds_tools.hpp"
#include "fleet.hpp"
#include "formats/dds/dds_common.hpp"
#include "udp_send.hpp"

namespace sf::cli {

// calibrate's usage and help (long: kept out of the table).
constexpr const char* kCalibrateUsage =
    "strainflow calibrate --robot ROBOT --recording REC --references CSV [--fit GROUPS] [--chain "
    "exact|superposition]\n"
    "                           [--zero REC [--shunt REC --shunt-strain E]] [--tolerance GROUP=SIGMA,...]\n"
    "                           [--cross-validate K] [--out CAL.yaml] [--report-json F] [--plot F.png] [--quiet]";
constexpr const char* kCalibrateHelp =
    "Fits corrections to the robot file and the board's nominal data from reference measurements of held poses:\n"
    "GROUPS, comma-separated, of gains, offsets (per strain channel), stations (gage sets along the links),\n"
    "lever_arm (torsion), encoders (joint offsets); default gains,offsets. Every parameter enters with its\n"
    "prior: a zero recording's offsets (--zero: the arm straight up, no payload), a shunt's gains (--shunt:\n"
    "the same pose, a shunt standing for strain E across every gage), else the tolerances (--tolerance:\n"
    "gains, offsets, stations, lever_arm, encoders, zero, gage_factor, zero_axial). Names what the poses\n"
    "leave near its prior, with what would determine it. Prints before/after and held-out EECP errors per\n"
    "pose (leave-one-pose-out, or K folds), the predicted worst error with its spread, and what a missing\n"
    "step would add; writes CAL.yaml (default calibration.yaml) with its provenance, for a graph's top-level\n"
    "`calibration:`. docs/calibration.md.";

const std::vector<Command>& commands() {
  static const std::vector<Command> table = {
      {"run",
       "strainflow run GRAPH [--set KEY=VALUE]... [--duration S] [--scans N]\n"
       "                      [--stats-json FILE] [--stats-dds NAME [--stats-domain D] [--stats-partition P]]\n"
       "                      [--view [ADDR:]PORT] [--robots LIST] [--summary-every S] [--verbose] [--quiet]",
       "Validates GRAPH and runs it until the driver ends, --duration or --scans is reached, or\n"
       "SIGINT/SIGTERM (then every queue drains and every sink flushes). KEY is a dotted path into\n"
       "the graph, e.g. nodes.acquire.rate_hz=5000. --view attaches a view sink (the live page,\n"
       "Foxglove WebSocket, /metrics) to the graph's last stage, on 127.0.0.1 unless ADDR is given.\n"
       "--robots 1-16 (or 1,3,5-8) runs one pipeline per robot id in this process: each node's robot_id\n"
       "set to the id, and {robot} in the graph and --set replaced by it ('est-{robot}.csv').\n"
       "--verbose prints which node runs on which worker thread, CPU and priority.\n"
       "--summary-every S prints a one-line summary every S seconds (a service's journal; no terminal needed).\n"
       "Exit: 0 completed, 1 a node failed, 2 bad input (nothing ran), 128+N stopped by signal N.",
       {"--set", "--duration", "--scans", "--stats-json", "--stats-dds", "--stats-domain", "--stats-partition",
        "--view", "--robots", "--summary-every", "--verbose", "--quiet", "--help"},
       cmd_run},
      {"validate",
       "strainflow validate GRAPH [--set KEY=VALUE]... [--robots LIST]",
       "Checks GRAPH as run would (keys, parameters, plugins, channels, edges) and prints its nodes;\n"
       "exit 0 if it would run, 2 with the file, line, column and key of the first fault.",
       {"--set", "--robots", "--help"},
       cmd_validate},
      {"doctor",
       "strainflow doctor GRAPH [--set KEY=VALUE]...",
       "Checks this machine for what GRAPH needs, one line a check (ok, warn, FAIL with the fix): the plugin\n"
       "folders' ownership (the loader's rules), CPUs and their isolation against the nodes' cpu:, real-time\n"
       "and memory-lock limits against priority: and lock_memory:, the clock source, CYCLONEDDS_URI's\n"
       "interfaces, free disk for each recording sink at the driver's rate, and whether the board's address\n"
       "answers (udp: the port is free; modbus: the module takes a connection).\n"
       "Exit: 0 nothing failed, 1 a check failed, 2 the graph is refused.",
       {"--set", "--help"},
       cmd_doctor},
      {"stress",
       "strainflow stress GRAPH [--set KEY=VALUE]... [--p99-us US] [--step-s S] [--max-rate R] [--json]",
       "Finds the highest rate GRAPH sustains here: doubles the driver's rate_hz each step (then bisects)\n"
       "until a scan is dropped, the p99 latency to a sink passes --p99-us (default max_latency_us +\n"
       "1000), a queue stays full or the driver falls behind; prints rate against p50/p99/max latency\n"
       "and the limiting node. With rate_hz: max, tries block sizes and thread mappings instead.",
       {"--set", "--p99-us", "--step-s", "--max-rate", "--json", "--help"},
       cmd_stress},
      {"plugins",
       "strainflow plugins [NAME]",
       "Lists every plugin on the search path (the graph's plugin_path, $STRAINFLOW_PLUGIN_PATH, the\n"
       "build's and the install's plugin folders), or NAME's parameter schema.",
       {"--help"},
       cmd_plugins},
      {"echo",
       "strainflow echo TOPIC [--robot ID] [--csv] [--count N] [--timeout S] [--domain D]\n"
       "                       [--partition P] [--profile sensor|reliable] [--warmup S] [--quiet]",
       "Prints the samples of TOPIC (state, tips, raw, stats), counts sequence gaps and, at the end,\n"
       "the latency from acquisition (same host only), from --warmup seconds after the first sample.",
       {"--robot", "--csv", "--count", "--timeout", "--domain", "--partition", "--profile", "--warmup", "--quiet",
        "--help"},
       sf::cmd_echo},
      {"monitor",
       "strainflow monitor [--domain D] [--partition P] [--timeout S]",
       "Shows every pipeline on the domain that runs with --stats-dds.",
       {"--domain", "--partition", "--timeout", "--help"},
       sf::cmd_monitor},
      {"convert",
       "strainflow convert [--salvage] [--compression zstd|lz4|none] [--robot FILE] [--state-rate HZ] [--scans-only]\n"
       "                   IN OUT",
       "Between a .sfrec recording, an .mcap file, an HDF5 file (.h5) and a Scan CSV (.csv), each way,\n"
       "by OUT's extension; "
       "an .mcap to an .mcap rewrites it with its summary (a file left by a killed run). IN is known by\n"
       "its content. OUT is written whole (through a temporary file) or not at all, and may not be IN.\n"
       "A damaged recording is an error naming the block; --salvage skips damaged .sfrec blocks and\n"
       "reports the sequence numbers lost. --compression: MCAP chunks (default zstd).\n"
       "An .mcap is a ROS 2 bag: from a recording that holds the estimate, the arm's topics too (ee_pose,\n"
       "tf, joint_states, arm_markers, at most --state-rate scans/s, default 100, 0 every scan), made\n"
       "with the recording's robot; --robot FILE gives it when the recording's names a URDF it does not\n"
       "carry (the file must be the one recorded with). --scans-only writes the scans alone.",
       {"--salvage", "--compression", "--robot", "--state-rate", "--scans-only", "--help"},
       sf::cmd_convert},
      {"calibrate",
       kCalibrateUsage,
       kCalibrateHelp,
       {"--robot", "--recording", "--references", "--zero", "--shunt", "--shunt-strain", "--tolerance", "--fit",
        "--chain", "--cross-validate", "--out", "--report-json", "--plot", "--quiet", "--help"},
       sf::cmd_calibrate},
      {"udp-send",
       "strainflow udp-send [--host H] [--port P] [--board ID] [--channels C] [--scans-per-packet K]\n"
       "                           [--packets N] [--rate PPS] [--loss p] [--dup p] [--reorder p] [--garbage p]\n"
       "                           [--seed S] [--first-seq Q] [--window W]",
       "Emulates a networked ADC for the udp driver, with faults injected on purpose.",
       {"--host", "--port", "--board", "--channels", "--scans-per-packet", "--packets", "--rate", "--loss", "--dup",
        "--reorder", "--garbage", "--seed", "--first-seq", "--window", "--help"},
       sf::cmd_udp_send},
  };
  return table;
}

const Command* find_command(const std::string& name) {
  for (const auto& c : commands())
    if (name == c.name) return &c;
  return nullptr;
}

void print_overview(std::FILE* f) {
  std::fprintf(f, "strainflow %s: strain-gage scans to the deflected pose of a flexible arm\n\nusage:\n",
               STRAINFLOW_VERSION_STRING);
  for (const auto& c : commands()) std::fprintf(f, "  %s\n", c.usage);
  std::fprintf(f,
               "  strainflow --version\n\n"
               "strainflow COMMAND --help says more about each.\n"
               "Exit: 0 completed, 1 a node failed, 2 bad input, 128+N stopped by signal N.\n");
}

void print_help(std::FILE* f, const Command& c) { std::fprintf(f, "usage: %s\n\n%s\n", c.usage, c.help); }

int usage_error(const std::string& cmd, const std::string& err) {
  std::fprintf(stderr, "strainflow %s: %s\n", cmd.c_str(), err.c_str());
  if (const Command* c = find_command(cmd)) std::fprintf(stderr, "usage: %s\n", c->usage);
  return kExitUsage;
}

bool is_flag(const std::string& cmd, const std::string& opt) {
  const Command* c = find_command(cmd);
  if (!c) return false;
  for (const auto& f : c->flags)
    if (f == opt) return true;
  return false;
}

std::string unknown_option(const std::string& cmd, const std::string& opt) {
  const Command* c = find_command(cmd);
  const std::string near = c ? nearest(opt, c->flags) : "";
  return "unknown option '" + opt + "'" + (near.empty() ? "" : " (did you mean '" + near + "'?)");
}

bool option_number(const std::string& opt, const char* text, double& out, std::string& err) {
  if (!parse_number(text, out)) {
    err = opt + ": expected a finite number, found '" + text + "'";
    return false;
  }
  return true;
}

std::string format_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

bool option_count(const std::string& opt, const char* text, unsigned long long& out, std::string& err) {
  long long v = 0;
  if (!parse_integer(text, v) || v < 0) {
    err = opt + ": expected a whole number >= 0, found '" + text + "'";
    return false;
  }
  out = static_cast<unsigned long long>(v);
  return true;
}

// --view [ADDR:]PORT: "8080", "0.0.0.0:8080", "[::1]:8080".
bool parse_view(const std::string& v, std::string& bind, unsigned long long& port, std::string& err) {
  std::string p = v;
  bind = "127.0.0.1";
  const size_t colon = v.rfind(':');
  if (colon != std::string::npos) {
    bind = v.substr(0, colon);
    p = v.substr(colon + 1);
    if (bind.size() >= 2 && bind.front() == '[' && bind.back() == ']') bind = bind.substr(1, bind.size() - 2);
    if (bind.empty()) {
      err = "--view: expected [ADDR:]PORT, found '" + v + "'";
      return false;
    }
  }
  if (!option_count("--view", p.c_str(), port, err)) return false;
  if (port > 65535) {
    err = "--view: port " + p + " is above 65535";
    return false;
  }
  return true;
}

bool graph_argument(const std::string& cmd, const std::string& s, std::string& graph, std::string& err) {
  if (!s.empty() && s[0] == '-')
    err = unknown_option(cmd, s);
  else if (graph.empty())
    graph = s;
  else
    err = "unexpected argument '" + s + "'";
  return err.empty();
}

bool parse_graph_args(const std::string& cmd, int argc, char** argv, GraphArgs& a, std::string& err) {
  const bool run = cmd == "run";
  for (int i = 2; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) {
        err = s + " needs a value";
        return nullptr;
      }
      return argv[++i];
    };
    const char* v = nullptr;
    if (s == "--set") {
      if (!(v = value())) return false;
      a.sets.push_back(v);
    } else if (s.rfind("--set=", 0) == 0) {
      a.sets.push_back(s.substr(6));
    } else if (run && s == "--duration") {
      if (!(v = value()) || !option_number(s, v, a.duration, err)) return false;
      if (a.duration <= 0) {
        err = std::string("--duration: expected seconds > 0, found '") + v + "'";
        return false;
      }
    } else if (run && s == "--scans") {
      if (!(v = value()) || !option_count(s, v, a.scans, err)) return false;
      if (a.scans == 0) {
        err = std::string("--scans: expected a count > 0, found '") + v + "'";
        return false;
      }
    } else if (run && s == "--stats-json") {
      if (!(v = value())) return false;
      a.stats_json = v;
    } else if (run && s == "--stats-dds") {
      if (!(v = value())) return false;
      a.stats_dds = v;
    } else if (run && s == "--stats-domain") {
      if (!(v = value()) || !option_count(s, v, a.stats_domain, err)) return false;
      if (a.stats_domain > dds::kMaxDomain) {
        err = "--stats-domain: expected a DDS domain id in [0, " + std::to_string(dds::kMaxDomain) + "], found '" + v +
              "'";
        return false;
      }
    } else if (run && s == "--stats-partition") {
      if (!(v = value())) return false;
      a.stats_partition = v;
    } else if (run && s == "--view") {
      if (!(v = value()) || !parse_view(v, a.view_bind, a.view_port, err)) return false;
      a.view = true;
    } else if (s == "--robots") {
      if (!(v = value()) || !parse_robot_list(v, a.robots, err)) return false;
    } else if (run && s == "--summary-every") {
      if (!(v = value()) || !option_number(s, v, a.summary_every, err)) return false;
      if (!(a.summary_every >= 0.1 && a.summary_every <= 86400)) {
        err = std::string("--summary-every: expected seconds in [0.1, 86400], found '") + v + "'";
        return false;
      }
    } else if (run && (s == "--verbose" || s == "-v")) {
      a.verbose = true;
    } else if (run && (s == "--quiet" || s == "-q")) {
      a.quiet = true;
    } else if (!graph_argument(cmd, s, a.graph, err)) {
      return false;
    }
  }
  if (a.graph.empty()) {
    err = "missing GRAPH";
    return false;
  }
  return true;
}

}  // namespace sf::cli
