// SPDX-License-Identifier: Apache-2.0
// strainflow command line: dispatches to the subcommands (cli.cpp lists
// them). `strainflow COMMAND --help` prints a command's usage and exits 0.
#include <strainflow/abi.h>
#include <strainflow/version.h>

#include <cstdio>
#include <string>

#include "cli.hpp"
#include "core/src/value.hpp"

int main(int argc, char** argv) {
  using namespace sf::cli;
  if (argc < 2) {
    print_overview(stderr);
    return kExitUsage;
  }
  const std::string cmd = argv[1];
  if (cmd == "-h" || cmd == "--help" || cmd == "help") {
    print_overview(stdout);
    return kExitCompleted;
  }
  if (cmd == "--version" || cmd == "-V") {
    std::printf("strainflow %s (plugin ABI %d.%d)\n", STRAINFLOW_VERSION_STRING, SF_ABI_MAJOR, SF_ABI_MINOR);
    return kExitCompleted;
  }
  const Command* c = find_command(cmd);
  if (!c) {
    std::vector<std::string> names{"--help", "--version"};
    for (const auto& k : commands()) names.emplace_back(k.name);
    const std::string near = sf::nearest(cmd, names);
    std::fprintf(stderr, "strainflow: unknown command '%s'%s\n\n", cmd.c_str(),
                 near.empty() ? "" : (" (did you mean '" + near + "'?)").c_str());
    print_overview(stderr);
    return kExitUsage;
  }
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      print_help(stdout, *c);
      return kExitCompleted;
    }
    if (a == "--") break;
  }
  return c->run(argc, argv);
}
