// SPDX-License-Identifier: Apache-2.0
// Who may talk to the view, decided before a request is served: the Host a
// request names must be one of the view's own addresses (a DNS-rebinding
// page names its own host), an Origin it carries must be the view's own
// page or one the lab allows (a page on another site may not read the
// stream), and the process must have descriptors for every connection the
// view admits and the rest of the run.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace sf::view {

class Admission {
 public:
  // The view listens on `bind`:`port`; `allow_hosts` are more names it
  // answers to (a DNS name of the rig), `allow_origins` more page origins
  // ("https://app.foxglove.dev"). Listening on 0.0.0.0 or ::, every local
  // interface address and the host's name are its own.
  Admission(const std::string& bind, uint16_t port, const std::vector<std::string>& allow_hosts,
            const std::vector<std::string>& allow_origins);
  // "" if a request with this Host header (and Origin, "" when absent) may
  // be served; else why not, for the reply.
  std::string refuse(std::string_view host, std::string_view origin) const;
  const std::vector<std::string>& hosts() const { return hosts_; }

 private:
  std::vector<std::string> hosts_;    // "name:port" and "name", lower case
  std::vector<std::string> origins_;  // "http://name:port", and the allowed ones as given
};

// Descriptors the rest of a run may hold beside the view's connections
// (sinks' files, DDS and UDP sockets, plugins, the terminal).
inline constexpr uint64_t kReservedDescriptors = 64;
// Raises the soft RLIMIT_NOFILE towards the hard one when it is below
// `connections` + kReservedDescriptors; "" if it then covers them, else
// the refusal with both numbers and the fix.
std::string ensure_descriptors(uint64_t connections);

}  // namespace sf::view
