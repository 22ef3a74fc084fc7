// SPDX-License-Identifier: Apache-2.0
// strainflow doctor GRAPH: checks this machine for what the graph needs and
// says what is wrong and how to fix it. Each check prints one line: "ok",
// "warn" (works, but not as well as it could) or "FAIL" (the run would be
// refused or would lose data), with the fix. Exit 0: nothing failed; 1: a
// check failed; 2: the graph itself is refused (as validate).
#include <arpa/inet.h>
#include <fcntl.h>
#include <grp.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <pwd.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "core/src/loader.hpp"
#include "core/src/machine.hpp"
#include "core/src/plugin_file.hpp"
#include "core/src/stats.hpp"
#include "fleet.hpp"
#include "formats/serial/serial_port.hpp"
#include "model/src/robot_files.hpp"

namespace fs = std::filesystem;

namespace sf::cli {
namespace {

struct Report {
  int failed = 0, warned = 0;
  void ok(const std::string& what) { std::printf("ok    %s\n", what.c_str()); }
  void warn(const std::string& what, const std::string& fix) {
    ++warned;
    std::printf("warn  %s\n      fix: %s\n", what.c_str(), fix.c_str());
  }
  void fail(const std::string& what, const std::string& fix) {
    ++failed;
    std::printf("FAIL  %s\n      fix: %s\n", what.c_str(), fix.c_str());
  }
};

std::string param(const NodePlan& n, const std::string& key) {
  const ParamValue* p = n.find_param(key);
  return p ? p->text : "";
}

std::string read_line(const std::string& path) {
  std::ifstream f(path);
  std::string s;
  std::getline(f, s);
  return s;
}

// "0-3,6" into the CPU numbers.
std::set<int> cpu_list(const std::string& text) {
  std::set<int> out;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    if (part.empty()) continue;
    const size_t dash = part.find('-');
    const int a = std::atoi(part.c_str()), b = dash == std::string::npos ? a : std::atoi(part.c_str() + dash + 1);
    for (int c = a; c <= b && c - a < 4096; ++c) out.insert(c);
  }
  return out;
}

// The effective capability bit `bit` of this process (/proc/self/status).
bool has_capability(int bit) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("CapEff:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> bit) & 1;
  return false;
}

std::string bytes(double b) {
  char s[32];
  if (b >= 1e12)
    std::snprintf(s, sizeof s, "%.1f TB", b / 1e12);
  else if (b >= 1e9)
    std::snprintf(s, sizeof s, "%.1f GB", b / 1e9);
  else if (b >= 1e6)
    std::snprintf(s, sizeof s, "%.0f MB", b / 1e6);
  else
    std::snprintf(s, sizeof s, "%.0f kB", b / 1e3);
  return s;
}

void check_plugins(const GraphPlan& plan, Report& r) {
  PluginRegistry reg(plan.plugin_path);
  for (const auto& dir : reg.search_path()) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    int n = 0, bad = 0;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("sf_", 0) != 0 || e.path().extension() != ".so") continue;
      ++n;
      try {
        trusted_plugin_path(e.path().string());
      } catch (const std::exception& x) {
        ++bad;
        r.fail(std::string("plugin folder ") + dir + ": " + x.what(),
               "make the file and every folder above it owned by root (or this user) and writable by no one else: "
               "chown root: FILE; chmod go-w FILE");
      }
    }
    if (n && !bad)
      r.ok("plugin folder " + dir + ": " + std::to_string(n) + " plugins, owned and writable as the loader requires");
  }
}

void check_cpus(const GraphPlan& plan, Report& r) {
  cpu_set_t set;
  CPU_ZERO(&set);
  sched_getaffinity(0, sizeof set, &set);
  const int allowed = CPU_COUNT(&set);
  const std::set<int> isolated = cpu_list(read_line("/sys/devices/system/cpu/isolated"));
  const size_t workers = plan.workers.size();
  if (static_cast<size_t>(allowed) < workers && !plan.threads.is(Threads::Mode::kAuto))
    r.warn("the graph runs " + std::to_string(workers) + " worker threads on " + std::to_string(allowed) + " CPUs",
           "threads: auto fuses stages onto fewer workers; or give the process more CPUs");
  else
    r.ok(std::to_string(allowed) + " CPUs for " + std::to_string(workers) + " worker threads");
  for (const auto& n : plan.nodes) {
    const std::vector<int>& cpus = plan.workers[static_cast<size_t>(n.worker)].cpus;
    if (cpus.empty() || n.fused) continue;
    for (int c : cpus) {
      if (c >= CPU_SETSIZE || !CPU_ISSET(c, &set))
        r.fail("node " + n.name + ": cpu " + std::to_string(c) + " is not one this process may run on",
               "change the node's cpu: to one of the process's CPUs (taskset -p " + std::to_string(getpid()) + ")");
      else if (!isolated.count(c))
        r.warn("node " + n.name + ": cpu " + std::to_string(c) + " is not isolated: other processes share it",
               "boot with isolcpus=" + std::to_string(c) + " nohz_full=" + std::to_string(c) +
                   " (kernel command line) for its latency");
      else
        r.ok("node " + n.name + ": cpu " + std::to_string(c) + ", isolated");
    }
  }
}

// What schedule_graph checks when it loads a graph (doctor loads it with
// those checks off), said with the fix.
void check_realtime(const GraphPlan& plan, Report& r) {
  int prio = 0;
  for (const auto& w : plan.workers) prio = std::max(prio, w.fifo_priority);
  if (prio > 0) {
    sched_param want{}, was{};
    want.sched_priority = prio;
    const int was_policy = sched_getscheduler(0);
    sched_getparam(0, &was);
    const bool allowed = sched_setscheduler(0, SCHED_FIFO, &want) == 0;
    const int e = errno;
    sched_setscheduler(0, was_policy, &was);
    rlimit rl{};
    getrlimit(RLIMIT_RTPRIO, &rl);
    const std::string limit = rl.rlim_cur == RLIM_INFINITY ? "unlimited" : std::to_string(rl.rlim_cur);
    if (allowed)
      r.ok("priority fifo:" + std::to_string(prio) + ": allowed (" +
           (has_capability(23) ? "CAP_SYS_NICE" : "ulimit -r " + limit) + ")");
    else
      r.fail("priority fifo:" + std::to_string(prio) + " is not allowed: " + std::strerror(e) + " (ulimit -r " + limit +
                 ", no CAP_SYS_NICE)",
             "ulimit -r " + std::to_string(prio) +
                 " (or /etc/security/limits.d); for the service, the drop-in "
                 "/usr/share/strainflow/systemd/realtime.conf (LimitRTPRIO); a cgroup with real-time time");
  }
  if (plan.lock_memory) {
    rlimit rl{};
    getrlimit(RLIMIT_MEMLOCK, &rl);
    const double need = static_cast<double>(plan.pool_bytes) + (64u << 20);  // the pool, the libraries, the stacks
    if (has_capability(14))  // CAP_IPC_LOCK (root without it is bound by the limit too)
      r.ok("lock_memory: allowed (CAP_IPC_LOCK)");
    else if (rl.rlim_cur != RLIM_INFINITY && static_cast<double>(rl.rlim_cur) < need)
      r.fail("lock_memory: true, but ulimit -l allows " + bytes(static_cast<double>(rl.rlim_cur)) +
                 " (the pool alone is " + bytes(static_cast<double>(plan.pool_bytes)) + ")",
             "ulimit -l unlimited; for the service, the drop-in /usr/share/strainflow/systemd/realtime.conf "
             "(LimitMEMLOCK)");
    else
      r.ok("lock_memory: ulimit -l allows it");
  }
}

std::string micros(uint64_t ns) {
  char s[32];
  if (ns >= 1'000'000)
    std::snprintf(s, sizeof s, "%.2f ms", static_cast<double>(ns) / 1e6);
  else
    std::snprintf(s, sizeof s, "%.1f us", static_cast<double>(ns) / 1e3);
  return s;
}

// How late this machine wakes a sleeping thread, measured for a second
// with the driver's worker's CPUs and priority: no run's worst latency can
// be below it, whatever the graph.
void check_wakeup(const GraphPlan& plan, Report& r) {
  const WorkerPlan& w = plan.workers[static_cast<size_t>(plan.nodes[0].worker)];
  constexpr int64_t kPeriod = 100'000;  // 10 kHz deadlines
  const WakeupLateness l = measure_wakeup_lateness(1.0, kPeriod, w.cpus, w.fifo_priority);
  utsname u{};
  uname(&u);
  const bool rt_kernel = read_line("/sys/kernel/realtime") == "1" || std::strstr(u.version, "PREEMPT_RT");
  // What the probe ran with: a refused CPU set leaves both as they were
  // (apply_thread_settings stops there), a refused priority the CPUs set.
  std::string how = policy_text(l.refused.empty() ? w.fifo_priority : 0);
  if (!w.cpus.empty() && l.refused.rfind("cpu:", 0) != 0) how += ", " + cpus_text(w.cpus);
  how += rt_kernel ? ", PREEMPT_RT kernel" : ", kernel without PREEMPT_RT";
  if (!l.refused.empty()) how += "; refused: " + l.refused;
  const std::string what = "wake-up lateness of this machine, a thread sleeping to 10 kHz deadlines for 1 s (" + how +
                           "): p50 " + micros(l.p50_ns) + ", p99 " + micros(l.p99_ns) + ", max " + micros(l.max_ns) +
                           " (" + std::to_string(l.samples) + " wakes)";
  if (l.max_ns > 1'000'000)
    r.warn(what + ": no run here can promise a worst-case latency below " + micros(l.max_ns),
           std::string(w.fifo_priority ? "" : "priority: fifo:80 on the driver (and the stages); ") +
               "isolated CPUs for the pipeline (isolcpus= nohz_full=, then cpu: on its nodes)" +
               (rt_kernel ? "" : "; a PREEMPT_RT kernel (linux-image-rt-amd64)") +
               "; a machine of its own rather than a shared virtual one");
  else
    r.ok(what);
}

void check_clock(Report& r) {
  const std::string cs = read_line("/sys/devices/system/clocksource/clocksource0/current_clocksource");
  if (cs.empty())
    r.warn("clock source: unknown (no /sys/devices/system/clocksource)", "none needed on this kernel");
  else if (cs == "tsc" || cs == "arch_sys_counter" || cs == "kvm-clock")
    r.ok("clock source " + cs + ": timestamps read in user space, tens of ns");
  else
    r.warn("clock source " + cs + ": each timestamp is a slow read (microseconds), the latency figures with it",
           "tsc where the CPU's is stable: clocksource=tsc tsc=reliable on the kernel command line");
}

void check_dds(const GraphPlan& plan, Report& r) {
  bool dds = false;
  for (const auto& n : plan.nodes)
    dds = dds || n.plugin == "dds" || n.plugin == "dds_in" || n.plugin == "ros2" || n.plugin == "ros2_joints";
  if (!dds) return;
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (!uri || !*uri) {
    r.warn("CYCLONEDDS_URI is not set: Cyclone DDS picks a network interface itself",
           "on a rig with several networks, name the robot's: CYCLONEDDS_URI=file:///etc/strainflow/cyclonedds.xml "
           "(pipeline_configs/cyclonedds-two-hosts.xml shows one)");
    return;
  }
  std::string text = uri;
  std::string file = text.rfind("file://", 0) == 0 ? text.substr(7) : (text.find('<') == std::string::npos ? text : "");
  if (!file.empty()) {
    std::ifstream f(file);
    if (!f) {
      r.fail("CYCLONEDDS_URI names " + file + ", which cannot be read", "point it at a readable Cyclone XML file");
      return;
    }
    std::stringstream ss;
    ss << f.rdbuf();
    text = ss.str();
  }
  std::set<std::string> names, addrs;
  ifaddrs* ifs = nullptr;
  if (getifaddrs(&ifs) == 0) {
    for (ifaddrs* i = ifs; i; i = i->ifa_next) {
      names.insert(i->ifa_name);
      if (i->ifa_addr && i->ifa_addr->sa_family == AF_INET) {
        char b[INET_ADDRSTRLEN];
        inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr, b, sizeof b);
        addrs.insert(b);
      }
    }
    freeifaddrs(ifs);
  }
  const std::regex named(R"re(<NetworkInterface[^>]*name="([^"]+)")re"),
      address(R"re(<NetworkInterface[^>]*address="([^"]+)")re"), old(R"(<NetworkInterfaceAddress>\s*([^<\s]+)\s*<)");
  int seen = 0;
  for (const auto* re : {&named, &address, &old})
    for (std::sregex_iterator it(text.begin(), text.end(), *re), end; it != end; ++it) {
      const std::string v = (*it)[1];
      ++seen;
      if (names.count(v) || addrs.count(v))
        r.ok("CYCLONEDDS_URI: interface " + v + " is up on this machine");
      else
        r.fail(
            "CYCLONEDDS_URI: interface " + v + " is not on this machine (it has: " +
                [&] {
                  std::string s;
                  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
                  return s;
                }() +
                ")",
            "name one of this machine's interfaces in the Cyclone XML");
    }
  if (!seen) r.ok("CYCLONEDDS_URI is set (no interface named in it: Cyclone picks one)");
}

// Scans per second the driver makes, if its parameters say (0: unknown).
double driver_rate(const GraphPlan& plan) {
  const NodePlan& d = plan.nodes[0];
  const std::string r = param(d, "rate_hz");
  if (r.empty() || r == "max") return r == "max" ? -1 : 0;
  return std::atof(r.c_str());
}

void check_disk(const GraphPlan& plan, Report& r) {
  const double rate = driver_rate(plan);
  for (const auto& n : plan.nodes) {
    if (n.kind != SF_KIND_SINK) continue;
    const std::string path = param(n, "path");
    if (path.empty() || (n.plugin != "record" && n.plugin != "mcap" && n.plugin != "csv" && n.plugin != "hdf5"))
      continue;
    const fs::path dir = fs::absolute(path).parent_path();
    struct statvfs st {};
    if (statvfs(dir.c_str(), &st) != 0) {
      r.fail("node " + n.name + ": the folder of " + path + " cannot be read: " + std::strerror(errno),
             "create it, writable by the user that runs strainflow");
      continue;
    }
    if (access(dir.c_str(), W_OK) != 0) {
      r.fail("node " + n.name + ": " + dir.string() + " is not writable by this user",
             "chown the folder to the user that runs strainflow (the service's: strainflow), or write under "
             "/var/lib/strainflow");
      continue;
    }
    const double free = static_cast<double>(st.f_bavail) * static_cast<double>(st.f_frsize);
    // Bytes a scan takes: 8 per channel it sees, its sequence number, time
    // and flags (CSV text takes about 2.5 times as much).
    const bool everything = n.in_names.empty() || (n.in_names.size() == 1 && n.in_names[0] == "*");
    const double channels = static_cast<double>(everything ? n.visible_names.size() : n.in_names.size());
    const double per_scan = (8.0 * channels + 20) * (n.plugin == "csv" ? 2.5 : 1.0);
    if (rate <= 0) {
      r.ok("node " + n.name + ": " + bytes(free) + " free for " + path + " (the driver's rate is " +
           (rate < 0 ? "max: as fast as it goes" : "not known") + ")");
      continue;
    }
    const double hours = free / (per_scan * rate) / 3600;
    char what[256];
    char room[32];
    if (hours < 1)
      std::snprintf(room, sizeof room, "%.1f minutes", hours * 60);
    else
      std::snprintf(room, sizeof room, "%.1f hours", hours);
    std::snprintf(what, sizeof what, "node %s: %s free for %s: %s at %g scans/s (%.0f bytes a scan)", n.name.c_str(),
                  bytes(free).c_str(), path.c_str(), room, rate, per_scan);
    if (hours < 1)
      r.fail(what, "free space, or a bigger disk (mcap: max_file_mb rotates files, so old ones can be moved off)");
    else if (hours < 24)
      r.warn(what, "an all-day recording needs 24 hours' room: free space or another disk");
    else
      r.ok(what);
  }
}

// Whether host:port takes a TCP connection within 1 s.
std::string tcp_answers(const std::string& host, const std::string& port) {
  addrinfo hints{}, *res = nullptr;
  hints.ai_socktype = SOCK_STREAM;
  if (const int e = getaddrinfo(host.c_str(), port.c_str(), &hints, &res); e != 0) return gai_strerror(e);
  const int fd = socket(res->ai_family, SOCK_STREAM | SOCK_NONBLOCK, 0);
  std::string why;
  if (fd < 0) {
    why = std::strerror(errno);
  } else if (connect(fd, res->ai_addr, res->ai_addrlen) != 0 && errno != EINPROGRESS) {
    why = std::strerror(errno);
  } else {
    pollfd p{fd, POLLOUT, 0};
    int err = 0;
    socklen_t len = sizeof err;
    if (poll(&p, 1, 1000) != 1)
      why = "no answer within 1 s";
    else if (getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) == 0 && err)
      why = std::strerror(err);
  }
  if (fd >= 0) close(fd);
  freeaddrinfo(res);
  return why;
}

// A serial board's port: there, a terminal, ours to open, and no other
// process's. Not opened: opening one resets many boards (an Arduino's
// DTR), and a run should see the board's first line.
void check_serial(const NodePlan& d, Report& r) {
  const std::string dev = param(d, "device"), what = "driver " + d.name + ": serial port " + dev;
  struct stat st {};
  if (::stat(dev.c_str(), &st) != 0) {
    r.fail(what + ": " + std::strerror(errno),
           "plug the board in, and name it by its stable link (ls -l /dev/serial/by-id/)");
    return;
  }
  if (!S_ISCHR(st.st_mode)) {
    r.fail(what + " is not a terminal device", "name the board's tty (/dev/ttyACM0, /dev/serial/by-id/...)");
    return;
  }
  const group* g = getgrgid(st.st_gid);
  const std::string grp = g ? g->gr_name : std::to_string(st.st_gid);
  if (::access(dev.c_str(), R_OK | W_OK) != 0)
    r.fail(what + ": " + std::strerror(errno) + " (owned by group " + grp + ")",
           "usermod -aG " + grp + " $USER, then log in again");
  else
    r.ok(what + " can be opened (group " + grp + ")");
  // The service runs as user strainflow (docs/deployment.md): in the group?
  if (const passwd* svc = getpwnam("strainflow"); svc && st.st_gid != svc->pw_gid && g) {
    bool member = false;
    for (char** m = g->gr_mem; m && *m && !member; ++m) member = std::string(*m) == "strainflow";
    if (!member)
      r.warn(what + ": the service's user strainflow is not in group " + grp, "usermod -aG " + grp + " strainflow");
  }
  const std::vector<int> pids = serial::holders_of(dev);
  if (!pids.empty()) {
    std::string who;
    for (int pid : pids)
      who += (who.empty() ? "" : ", ") + std::to_string(pid) + " (" +
             read_line("/proc/" + std::to_string(pid) + "/comm") + ")";
    r.fail(what + " is held by pid " + who, "stop it first (a serial monitor, ModemManager, another strainflow)");
  }
  // An FTDI adapter hands bytes on every latency_timer ms (16 by default).
  std::error_code ec;
  const std::string base = fs::canonical(dev, ec).filename().string();
  const std::string timer = read_line("/sys/bus/usb-serial/devices/" + base + "/latency_timer");
  if (!timer.empty() && std::atoi(timer.c_str()) > 1)
    r.warn(what + ": the USB adapter's latency_timer is " + timer + " ms (bytes wait that long)",
           "echo 1 > /sys/bus/usb-serial/devices/" + base + "/latency_timer (or a udev rule)");
}

void check_devices(const GraphPlan& plan, Report& r) {
  const NodePlan& d = plan.nodes[0];
  if (d.plugin == "serial") check_serial(d, r);
  if (d.plugin == "udp") {
    const std::string bind_to = param(d, "bind"), port = param(d, "port");
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(std::atoi(port.c_str())));
    if (inet_pton(AF_INET, bind_to.c_str(), &a.sin_addr) != 1) {
      r.fail("driver " + d.name + ": bind " + bind_to + " is not an IPv4 address of this machine",
             "name one (ip -4 addr)");
    } else if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      const int e = errno;
      r.fail("driver " + d.name + ": UDP " + bind_to + ":" + port + " cannot be bound: " + std::strerror(e),
             e == EADDRINUSE ? "another process has the port (ss -ulpn sport = :" + port + "): stop it, or change port"
                             : "bind an address this machine has (ip -4 addr)");
    } else {
      r.ok("driver " + d.name + ": UDP " + bind_to + ":" + port + " is free to receive the board's packets");
    }
    if (fd >= 0) close(fd);
  } else if (d.plugin == "modbus") {
    const std::string host = param(d, "host"), port = param(d, "port");
    const std::string why = tcp_answers(host, port);
    if (why.empty())
      r.ok("driver " + d.name + ": the Modbus-TCP module at " + host + ":" + port + " answers");
    else
      r.fail("driver " + d.name + ": the Modbus-TCP module at " + host + ":" + port + " does not answer: " + why,
             "check its power, cable and address (ping " + host + "), and that nothing else polls it");
  } else if (d.plugin == "replay") {
    r.ok("driver " + d.name + ": replays " + param(d, "path"));
  } else if (d.plugin == "sim") {
    r.ok("driver " + d.name + ": the simulated board (no device)");
  }
}

}  // namespace

int cmd_doctor(int argc, char** argv) {
  GraphArgs a;
  std::string err;
  if (!parse_graph_args("doctor", argc, argv, a, err)) return usage_error("doctor", err);
  std::vector<FleetMember> fleet;
  try {
    fleet = load_fleet(a, LoadOptions{.machine_checks = false});  // reported below, with the fix
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow: %s\n", e.what());
    return kExitUsage;
  }
  const GraphPlan& plan = *fleet[0].plan;
  const passwd* pw = getpwuid(geteuid());
  std::printf("strainflow doctor: %s (as %s)\n", a.graph.c_str(), pw ? pw->pw_name : std::to_string(geteuid()).c_str());
  Report r;
  check_plugins(plan, r);
  check_cpus(plan, r);
  check_realtime(plan, r);
  check_clock(r);
  check_wakeup(plan, r);
  check_dds(plan, r);
  check_disk(plan, r);
  check_devices(plan, r);
  std::printf("%d failed, %d warnings\n", r.failed, r.warned);
  return r.failed ? kExitFailed : kExitCompleted;
}

}  // namespace sf::cli
