// SPDX-License-Identifier: Apache-2.0
// What every subcommand of the strainflow CLI shares: exit codes, the
// usage table, --help, and unknown names answered with the nearest known.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace sf::cli {

// Exit codes: say how a run ended.
constexpr int kExitCompleted = 0;  // the driver ended (end of data, --scans, --duration)
constexpr int kExitFailed = 1;     // a node failed while running
constexpr int kExitUsage = 2;      // bad command line, graph or plugin: nothing ran
constexpr int kExitSignal = 128;   // + signal number, after a clean drain

struct Command {
  const char* name;
  const char* usage;  // the lines after "usage: "
  const char* help;   // what it does, a few lines
  std::vector<std::string> flags;
  int (*run)(int argc, char** argv);  // argv[1] is the command's name
};

const std::vector<Command>& commands();
const Command* find_command(const std::string& name);

void print_overview(std::FILE* f);  // every command's usage
void print_help(std::FILE* f, const Command& c);
// "strainflow CMD: ERR" and the command's usage on stderr; returns kExitUsage.
int usage_error(const std::string& cmd, const std::string& err);
// Whether `opt` is one of command `cmd`'s flags.
bool is_flag(const std::string& cmd, const std::string& opt);
// "unknown option '--dura' (did you mean '--duration'?)" for command `cmd`.
std::string unknown_option(const std::string& cmd, const std::string& opt);

// A whole-string number for an option; false (and `err` set) otherwise.
bool option_number(const std::string& opt, const char* text, double& out, std::string& err);
std::string format_number(double v);  // %g
bool option_count(const std::string& opt, const char* text, unsigned long long& out, std::string& err);

// run and validate: GRAPH, --set, and run's options.
struct GraphArgs {
  std::string graph;
  std::vector<std::string> sets;
  double duration = 0;
  unsigned long long scans = 0;
  std::string stats_json;
  std::string stats_dds;                // publish statistics on DDS under this pipeline name
  unsigned long long stats_domain = 0;  // ... on this domain
  std::string stats_partition;          // ... and partition
  bool view = false;                    // --view [ADDR:]PORT
  std::string view_bind;
  unsigned long long view_port = 0;
  bool quiet = false;
  bool verbose = false;          // run: the worker mapping at start
  double summary_every = 0;      // run: a one-line summary every this many seconds (0: none)
  std::vector<uint32_t> robots;  // --robots: one pipeline per id (fleet.hpp)
};
bool parse_graph_args(const std::string& cmd, int argc, char** argv, GraphArgs& a, std::string& err);
// An argument none of a GRAPH command's options took: GRAPH if none yet,
// else an unexpected argument; an unknown option answered with the nearest.
bool graph_argument(const std::string& cmd, const std::string& s, std::string& graph, std::string& err);

// The subcommands.
int cmd_run(int argc, char** argv);
int cmd_validate(int argc, char** argv);
int cmd_doctor(int argc, char** argv);
int cmd_plugins(int argc, char** argv);
int cmd_stress(int argc, char** argv);

}  // namespace sf::cli
