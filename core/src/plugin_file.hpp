// SPDX-License-Identifier: Apache-2.0
// Before a plugin file is opened: may it be trusted, and is it a whole
// shared object for this machine? A plugin runs with the host's privileges,
// and dlopen of a truncated file dies of SIGBUS, so both are checked first.
#pragma once

#include <string>

namespace sf {

// The plugin's real path (symlinks resolved) if it and every folder from
// "/" down to it are safe, as OpenSSH's StrictModes has it: each owned by
// root or by the user running strainflow, none writable by group or others
// (a folder with the sticky bit, such as /tmp, may be: there only a file's
// owner may rename or remove it), and the plugin a regular file. Throws
// LoadError naming the file or folder at fault and why.
std::string trusted_plugin_path(const std::string& path);

// Refuses, naming the file, anything that is not a complete ELF shared
// object for this machine: a wrong magic, class, byte order or machine,
// and program headers, section headers or loadable segments that reach
// past the end of the file (a truncated copy).
void check_elf(const std::string& path);

}  // namespace sf
