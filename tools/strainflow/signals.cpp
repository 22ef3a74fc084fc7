// SPDX-License-Identifier: Apache-2.0
#include "signals.hpp"

#include <unistd.h>

#include <csignal>

#include "cli.hpp"

namespace sf::cli {
namespace {

// The one mutable state of the process at namespace scope: written by the
// handlers (async-signal-safe: a sig_atomic_t store), read by the commands.
// A signal handler can reach nothing else (hence the NOLINTs).
volatile std::sig_atomic_t g_stop_signal = 0;  // NOLINT(cppcoreguidelines-avoid-non-const-global-variables)
volatile std::sig_atomic_t g_reload = 0;       // NOLINT(cppcoreguidelines-avoid-non-const-global-variables)

extern "C" void on_hangup(int) { g_reload = 1; }
extern "C" void on_stop(int sig) {
  if (g_stop_signal) {
    // A second signal: the user insists. Leave without draining.
    const char msg[] = "\nstrainflow: second signal, exiting without drain\n";
    (void)!write(2, msg, sizeof msg - 1);
    _exit(kExitSignal + sig);
  }
  g_stop_signal = sig;
}

}  // namespace

void install_signals(bool hangup_reloads) {
  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  if (!hangup_reloads) return;
  struct sigaction hup {};
  hup.sa_handler = on_hangup;
  sigemptyset(&hup.sa_mask);
  sigaction(SIGHUP, &hup, nullptr);
}

int stop_signal() { return g_stop_signal; }

bool take_reload() {
  if (!g_reload) return false;
  g_reload = 0;
  return true;
}

}  // namespace sf::cli
