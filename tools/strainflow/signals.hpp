// SPDX-License-Identifier: Apache-2.0
// The CLI's signals, for every command that runs until stopped: SIGINT and
// SIGTERM ask it to stop (a clean drain), a second of them exits at once
// without one, SIGHUP asks `run` to read its graph again. A handler can only
// set a flag, so the state is the process's own (signals.cpp); commands ask.
#pragma once

namespace sf::cli {

// Installs the handlers (again: harmless), before a long load so that a
// signal meanwhile is kept. SIGHUP is caught only where it reloads (run);
// elsewhere it ends the process as by default (a closed terminal).
void install_signals(bool hangup_reloads = false);
// The signal that asked to stop (SIGINT, SIGTERM), or 0.
int stop_signal();
// Whether SIGHUP arrived since the last call.
bool take_reload();

}  // namespace sf::cli
