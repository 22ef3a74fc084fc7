// SPDX-License-Identifier: Apache-2.0
#include "admission.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>

namespace sf::view {
namespace {

std::string lower(std::string_view s) {
  std::string o(s);
  for (char& c : o) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return o;
}

std::string trim(std::string_view s) {
  const size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
  return a == std::string_view::npos ? "" : std::string(s.substr(a, b - a + 1));
}

// An address as it stands in a Host header: IPv6 in brackets.
std::string host_form(const std::string& name) {
  return name.find(':') != std::string::npos && name.front() != '[' ? "[" + name + "]" : name;
}

// Every address of this host's interfaces, as text.
std::vector<std::string> interface_addresses() {
  std::vector<std::string> out;
  ifaddrs* all = nullptr;
  if (getifaddrs(&all) != 0) return out;
  for (ifaddrs* a = all; a; a = a->ifa_next) {
    if (!a->ifa_addr) continue;
    char buf[INET6_ADDRSTRLEN] = {};
    if (a->ifa_addr->sa_family == AF_INET)
      inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(a->ifa_addr)->sin_addr, buf, sizeof buf);
    else if (a->ifa_addr->sa_family == AF_INET6)
      inet_ntop(AF_INET6, &reinterpret_cast<sockaddr_in6*>(a->ifa_addr)->sin6_addr, buf, sizeof buf);
    if (*buf) out.emplace_back(buf);
  }
  freeifaddrs(all);
  return out;
}

}  // namespace

Admission::Admission(const std::string& bind, uint16_t port, const std::vector<std::string>& allow_hosts,
                     const std::vector<std::string>& allow_origins) {
  std::vector<std::string> names = {"localhost", "127.0.0.1", "::1", bind};
  if (bind == "0.0.0.0" || bind == "::") {
    for (auto& a : interface_addresses()) names.push_back(std::move(a));
    char h[256] = {};
    if (gethostname(h, sizeof h - 1) == 0 && *h) names.emplace_back(h);
  }
  for (const auto& h : allow_hosts) names.push_back(h);
  const std::string p = std::to_string(port);
  for (const auto& n : names) {
    const std::string h = lower(host_form(n));
    // Without the port too: a client that leaves it out names no other
    // host (DNS rebinding needs a name of the attacker's).
    hosts_.push_back(h + ":" + p);
    hosts_.push_back(h);
    origins_.push_back("http://" + h + ":" + p);
    if (port == 80) origins_.push_back("http://" + h);
  }
  for (const auto& o : allow_origins) origins_.push_back(lower(o));
}

std::string Admission::refuse(std::string_view host, std::string_view origin) const {
  const std::string h = lower(trim(host));
  if (h.empty()) return "a request without a Host header";
  if (std::find(hosts_.begin(), hosts_.end(), h) == hosts_.end())
    return "Host '" + h.substr(0, 128) + "' is not this view's address (allow_hosts names more)";
  const std::string o = lower(trim(origin));
  if (!o.empty() && std::find(origins_.begin(), origins_.end(), o) == origins_.end())
    return "Origin '" + o.substr(0, 128) + "' is not this view's page (allow_origins names more)";
  return "";
}

std::string ensure_descriptors(uint64_t connections) {
  const uint64_t need = connections + kReservedDescriptors;
  rlimit r{};
  if (getrlimit(RLIMIT_NOFILE, &r) != 0) return "";
  if (r.rlim_cur != RLIM_INFINITY && r.rlim_cur < need) {
    rlimit up = r;
    up.rlim_cur = r.rlim_max == RLIM_INFINITY ? need : std::min<rlim_t>(r.rlim_max, need);
    if (setrlimit(RLIMIT_NOFILE, &up) == 0) r = up;
  }
  if (r.rlim_cur != RLIM_INFINITY && r.rlim_cur < need)
    return "the process may open " + std::to_string(r.rlim_cur) + " descriptors (ulimit -n; hard limit " +
           std::to_string(r.rlim_max) + "), fewer than max_connections " + std::to_string(connections) + " + " +
           std::to_string(kReservedDescriptors) +
           " for the rest of the run: lower max_connections or raise the limit (LimitNOFILE= in the service)";
  return "";
}

}  // namespace sf::view
