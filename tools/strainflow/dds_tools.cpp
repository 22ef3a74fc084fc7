// SPDX-License-Identifier: Apache-2.0
#include "dds_tools.hpp"

#include <strainflow/abi.h>
#include <unistd.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "cli.hpp"
#include "formats/dds/dds_common.hpp"
#include "signals.hpp"

namespace sf {

namespace {

struct ToolArgs {
  std::string topic;
  long long robot = -1;
  bool csv = false, quiet = false;
  unsigned long long count = 0;
  double timeout_s = 0;
  double warmup_s = 0;  // echo: latency counted from this long after the first sample
  uint32_t domain = 0;
  std::string partition;
  std::string profile = "reliable";
};

bool parse(const char* cmd, int argc, char** argv, int from, bool want_topic, ToolArgs& a, std::string& err) {
  for (int i = from; i < argc; ++i) {
    const std::string s = argv[i];
    auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (s == "--csv") {
      a.csv = true;
    } else if (s == "--quiet" || s == "-q") {
      a.quiet = true;
    } else if (s == "--robot" || s == "--count" || s == "--timeout" || s == "--domain" || s == "--partition" ||
               s == "--profile" || s == "--warmup") {
      if (!(v = next())) {
        err = s + " needs a value";
        return false;
      }
      unsigned long long n = 0;
      const bool counted = s == "--robot" || s == "--count" || s == "--domain";
      if (counted && !cli::option_count(s, v, n, err)) return false;
      if (s == "--robot") {
        if (n > 4294967295ull) {
          err = "--robot: expected a robot id in [0, 4294967295], found '" + std::string(v) + "'";
          return false;
        }
        a.robot = static_cast<long long>(n);
      }
      if (s == "--count") a.count = n;
      if (s == "--domain") {
        if (n > dds::kMaxDomain) {
          err = "--domain: expected a DDS domain id in [0, " + std::to_string(dds::kMaxDomain) + "], found '" + v + "'";
          return false;
        }
        a.domain = static_cast<uint32_t>(n);
      }
      if (s == "--warmup" && (!cli::option_number(s, v, a.warmup_s, err) || a.warmup_s < 0)) {
        if (err.empty()) err = std::string("--warmup: expected seconds >= 0, found '") + v + "'";
        return false;
      }
      if (s == "--timeout" && (!cli::option_number(s, v, a.timeout_s, err) || a.timeout_s < 0)) {
        if (err.empty()) err = std::string("--timeout: expected seconds >= 0, found '") + v + "'";
        return false;
      }
      if (s == "--partition") {
        a.partition = v;
        if (const std::string why = dds::bad_partition(a.partition); !why.empty()) {
          err = "--partition: " + why;
          return false;
        }
      }
      if (s == "--profile") {
        a.profile = v;
        if (a.profile != "sensor" && a.profile != "reliable") {
          err = "--profile: expected sensor or reliable, found '" + a.profile + "'";
          return false;
        }
      }
    } else if (want_topic && a.topic.empty() && s[0] != '-') {
      a.topic = s;
    } else if (!s.empty() && s[0] == '-') {
      err = cli::unknown_option(cmd, s);
      return false;
    } else {
      err = "unexpected argument '" + s + "'";
      return false;
    }
  }
  if (want_topic && a.topic.empty()) {
    err = "missing TOPIC (state, tips, raw or stats)";
    return false;
  }
  return true;
}

// Sequence bookkeeping per robot: gaps, and samples out of order or twice.
struct SeqTrack {
  bool seen = false;
  uint64_t last = 0, gaps = 0, missing = 0, disorder = 0;
  void see(uint64_t first, uint64_t last_in_sample) {
    if (seen) {
      if (first > last + 1) {
        ++gaps;
        missing += first - last - 1;
      } else if (first <= last) {
        ++disorder;
      }
    }
    if (!seen || last_in_sample > last) last = last_in_sample;
    seen = true;
  }
};

// The header of echo --csv. State and tips say how many joints and links
// the arm has only in a sample: their header waits for the first.
void print_csv_header(dds::Topic topic, const void* first) {
  if (topic == dds::Topic::kState) {
    std::printf("robot_id,seq,t,x,y,z,dx,dy,dz,rx,ry,rz,flags");
    const auto* s = static_cast<const strainflow_EndEffectorState*>(first);
    for (uint32_t j = 1; j <= s->joints._length; ++j) std::printf(",j%u_x,j%u_y,j%u_z", j, j, j);
    std::printf("\n");
  }
  if (topic == dds::Topic::kTips) {
    std::printf("robot_id,seq");
    const auto* s = static_cast<const strainflow_LinkTips*>(first);
    for (uint32_t l = 1; l <= s->tips._length / channels::kTipQuantities; ++l)
      for (const char* q : channels::kTipNames) std::printf(",link%u_%s", l, q);
    std::printf("\n");
  }
  if (topic == dds::Topic::kRaw) std::printf("robot_id,first_seq,count,channel_count\n");
  if (topic == dds::Topic::kStats) std::printf("pipeline,node,plugin,scans_in,scans_out,dropped,gaps,p50_ns,p99_ns\n");
}

// A sample's robot id (-1: statistics, which have none).
long long robot_of(dds::Topic topic, const void* sample) {
  switch (topic) {
    case dds::Topic::kState:
      return static_cast<const strainflow_EndEffectorState*>(sample)->robot_id;
    case dds::Topic::kTips:
      return static_cast<const strainflow_LinkTips*>(sample)->robot_id;
    case dds::Topic::kRaw:
      return static_cast<const strainflow_ScanBlock*>(sample)->robot_id;
    default:
      return -1;
  }
}

// A sample's acquisition time (the newest scan's for a block; -1: none).
int64_t t_acq_of(dds::Topic topic, const void* sample) {
  switch (topic) {
    case dds::Topic::kState:
      return static_cast<const strainflow_EndEffectorState*>(sample)->t_acq_ns;
    case dds::Topic::kTips:
      return static_cast<const strainflow_LinkTips*>(sample)->t_acq_ns;
    case dds::Topic::kRaw: {
      const auto* b = static_cast<const strainflow_ScanBlock*>(sample);
      return b->t_acq_ns._length && b->t_acq_ns._buffer ? b->t_acq_ns._buffer[b->t_acq_ns._length - 1] : -1;
    }
    default:
      return -1;
  }
}

// One sample: counted in `track` and `scans` and printed, unless --robot
// filters it out (then false).
bool print_sample(dds::Topic topic, const void* sample, const ToolArgs& a, std::map<uint32_t, SeqTrack>& track,
                  unsigned long long& scans) {
  if (topic == dds::Topic::kState) {
    const auto* s = static_cast<const strainflow_EndEffectorState*>(sample);
    if (a.robot >= 0 && s->robot_id != a.robot) return false;
    track[s->robot_id].see(s->seq, s->seq);
    ++scans;
    if (!a.quiet) {
      std::printf(a.csv ? "%u,%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%u"
                        : "robot %u seq %llu t %.6f  EECP %.6f %.6f %.6f  deflection %.3e %.3e %.3e  rotation %.3e "
                          "%.3e %.3e  flags %u  joints",
                  s->robot_id, static_cast<unsigned long long>(s->seq), s->t, s->position.x, s->position.y,
                  s->position.z, s->deflection.x, s->deflection.y, s->deflection.z, s->rotation.x, s->rotation.y,
                  s->rotation.z, s->flags);
      for (uint32_t j = 0; j < s->joints._length; ++j) {
        const strainflow_Vec3& v = s->joints._buffer[j];
        std::printf(a.csv ? ",%.17g,%.17g,%.17g" : " (%.4f %.4f %.4f)", v.x, v.y, v.z);
      }
      std::printf("\n");
    }
  } else if (topic == dds::Topic::kTips) {
    const auto* s = static_cast<const strainflow_LinkTips*>(sample);
    if (a.robot >= 0 && s->robot_id != a.robot) return false;
    track[s->robot_id].see(s->seq, s->seq);
    ++scans;
    if (!a.quiet) {
      std::printf("%u%s%llu", s->robot_id, a.csv ? "," : " seq ", static_cast<unsigned long long>(s->seq));
      for (uint32_t k = 0; k < s->tips._length; ++k) std::printf(a.csv ? ",%.17g" : " %.4e", s->tips._buffer[k]);
      std::printf("\n");
    }
  } else if (topic == dds::Topic::kRaw) {
    const auto* s = static_cast<const strainflow_ScanBlock*>(sample);
    if (a.robot >= 0 && s->robot_id != a.robot) return false;
    if (s->count) track[s->robot_id].see(s->seq._buffer[0], s->seq._buffer[s->count - 1]);
    scans += s->count;
    if (!a.quiet)
      std::printf(a.csv ? "%u,%llu,%u,%u\n" : "robot %u first_seq %llu count %u channels %u\n", s->robot_id,
                  static_cast<unsigned long long>(s->first_seq), s->count, s->channel_count);
  } else {
    const auto* s = static_cast<const strainflow_NodeStats*>(sample);
    if (!a.quiet)
      std::printf(a.csv ? "%s,%s,%s,%llu,%llu,%llu,%llu,%llu,%llu\n"
                        : "%s %s (%s) in %llu out %llu dropped %llu gaps %llu p50 %llu ns p99 %llu ns\n",
                  s->pipeline, s->node, s->plugin, static_cast<unsigned long long>(s->scans_in),
                  static_cast<unsigned long long>(s->scans_out), static_cast<unsigned long long>(s->dropped_scans),
                  static_cast<unsigned long long>(s->gap_scans), static_cast<unsigned long long>(s->latency_p50_ns),
                  static_cast<unsigned long long>(s->latency_p99_ns));
  }
  return true;
}

}  // namespace

int cmd_echo(int argc, char** argv) {
  ToolArgs a;
  std::string err;
  if (!parse("echo", argc, argv, 2, true, a, err)) return cli::usage_error("echo", err);
  cli::install_signals();
  try {
    const dds::Topic topic = dds::parse_topic(a.topic);
    dds::QosSpec q;
    q.profile = a.profile;
    dds::Endpoint ep(a.domain, a.partition, topic, q, false);
    const dds_entity_t rd = ep.entity();
    const dds_entity_t ws = dds::check(dds_create_waitset(ep.participant()), "dds_create_waitset");
    const dds_entity_t cond = dds::check(dds_create_readcondition(rd, DDS_ANY_STATE), "dds_create_readcondition");
    dds::check_rc(dds_waitset_attach(ws, cond, 0), "dds_waitset_attach");
    // State and tips print theirs at the first sample (print_csv_header).
    bool header = !a.csv;
    if (!header && topic != dds::Topic::kState && topic != dds::Topic::kTips) {
      print_csv_header(topic, nullptr);
      header = true;
    }
    std::map<uint32_t, SeqTrack> track;
    std::map<uint32_t, std::set<dds_instance_handle_t>> publishers;  // per robot id
    bool idle = true;
    unsigned long long received = 0, scans = 0;
    std::vector<int64_t> latency_us;  // receipt minus acquisition (one host's clock)
    auto last = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point first_sample{}, last_sample{};
    constexpr int kMax = 1024;  // samples per take: a full-rate stream is drained in few calls
    // Samples of echo's own, read into take after take: Cyclone keeps a
    // sequence's buffer where it is large enough, so a warm reader
    // allocates nothing per sample (a loan's would, for every state's
    // joints and every tips' values).
    const dds_topic_descriptor_t* desc = dds::descriptor(topic);
    std::vector<char> store(static_cast<size_t>(kMax) * desc->m_size);
    static void* buf[kMax];
    for (int k = 0; k < kMax; ++k) buf[k] = store.data() + static_cast<size_t>(k) * desc->m_size;
    static dds_sample_info_t info[kMax];
    while (!cli::stop_signal() && (a.count == 0 || received < a.count)) {
      if (idle) dds::check_rc(dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(100)), "dds_waitset_wait");
      if (const char* bad = ep.incompatible_qos())
        std::fprintf(stderr,
                     "strainflow echo: a writer of %s offers QoS incompatible with this reader (--profile %s): %s\n",
                     dds::topic_name(topic), a.profile.c_str(), bad);
      const dds_return_t n = dds_take(cond, buf, info, kMax, kMax);
      if (n < 0) dds::fail("dds_take", n);
      idle = n < kMax;  // a full take: more is waiting, take again without waiting
      const auto now = std::chrono::steady_clock::now();
      if (n > 0) {
        last = last_sample = now;
        if (received == 0) first_sample = now;
      }
      if (n == 0 && a.timeout_s > 0 && std::chrono::duration<double>(now - last).count() > a.timeout_s) break;
      for (int k = 0; k < n && (a.count == 0 || received < a.count); ++k) {
        if (!info[k].valid_data) continue;
        if (!header) {
          print_csv_header(topic, buf[k]);
          header = true;
        }
        if (!print_sample(topic, buf[k], a, track, scans)) continue;
        ++received;
        const bool warm = std::chrono::duration<double>(now - first_sample).count() >= a.warmup_s;
        if (const int64_t t = t_acq_of(topic, buf[k]); t > 0 && warm) latency_us.push_back((sf::mono_ns() - t) / 1000);
        // Two writers of one robot id mix their samples: say so, once.
        if (const long long robot = robot_of(topic, buf[k]); robot >= 0) {
          auto& pubs = publishers[static_cast<uint32_t>(robot)];
          if (pubs.insert(info[k].publication_handle).second && pubs.size() == 2)
            std::fprintf(stderr,
                         "strainflow echo: robot %lld has samples on %s from 2 publishers: two pipelines publish the "
                         "same robot id (give each its own robot_id, partition or domain)\n",
                         robot, dds::topic_name(topic));
        }
      }
      if (!a.quiet) std::fflush(stdout);
    }
    for (void* b : buf) dds_sample_free(b, desc, DDS_FREE_CONTENTS);
    const double span = received ? std::chrono::duration<double>(last_sample - first_sample).count() : 0;
    std::fprintf(stderr, "strainflow echo: %s: %llu samples (%llu scans) over %.3f s", dds::topic_name(topic), received,
                 scans, span);
    for (const auto& t : track)
      std::fprintf(stderr, "; robot %u: last seq %llu, gaps %llu (%llu scans missing), out of order or repeated %llu",
                   t.first, static_cast<unsigned long long>(t.second.last),
                   static_cast<unsigned long long>(t.second.gaps), static_cast<unsigned long long>(t.second.missing),
                   static_cast<unsigned long long>(t.second.disorder));
    // From acquisition to here: meaningful when the acquiring pipeline runs
    // on this host (acquisition times are its CLOCK_MONOTONIC).
    if (!latency_us.empty()) {
      std::sort(latency_us.begin(), latency_us.end());
      const auto q = [&](double f) {
        return static_cast<long long>(latency_us[static_cast<size_t>(f * (latency_us.size() - 1))]);
      };
      std::fprintf(stderr, "; latency from acquisition (this host's clock) p50 %lld us p99 %lld us max %lld us", q(0.5),
                   q(0.99), static_cast<long long>(latency_us.back()));
    }
    std::fprintf(stderr, "\n");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow echo: %s\n", e.what());
    return 1;
  }
}

int cmd_monitor(int argc, char** argv) {
  ToolArgs a;
  std::string err;
  if (!parse("monitor", argc, argv, 2, false, a, err)) return cli::usage_error("monitor", err);
  cli::install_signals();
  try {
    dds::QosSpec q;
    q.profile = "sensor";
    dds::Endpoint ep(a.domain, a.partition, dds::Topic::kStats, q, false);
    const dds_entity_t cond =
        dds::check(dds_create_readcondition(ep.entity(), DDS_ANY_STATE), "dds_create_readcondition");
    std::map<std::pair<std::string, std::string>, strainflow_NodeStats> latest;
    std::map<std::pair<std::string, std::string>, std::pair<uint64_t, double>> prev;  // scans_out, elapsed
    const bool tty = isatty(1);
    const auto t0 = std::chrono::steady_clock::now();
    while (!cli::stop_signal()) {
      struct timespec ts {
        0, 500'000'000
      };
      nanosleep(&ts, nullptr);
      constexpr int kMax = 256;
      void* buf[kMax] = {};
      dds_sample_info_t info[kMax];
      const dds_return_t n = dds_take(cond, buf, info, kMax, kMax);
      if (n < 0) dds::fail("dds_take", n);
      for (int k = 0; k < n; ++k)
        if (info[k].valid_data) {
          const auto* s = static_cast<const strainflow_NodeStats*>(buf[k]);
          latest[{s->pipeline, s->node}] = *s;
        }
      if (n > 0) dds::check_rc(dds_return_loan(cond, buf, n), "dds_return_loan");
      if (tty) std::printf("\033[H\033[2J");
      std::printf("%-16s %-12s %-10s %12s %12s %10s %10s %9s %9s %9s\n", "pipeline", "node", "plugin", "scans/s",
                  "scans out", "dropped", "gaps", "queue", "p50 us", "p99 us");
      for (const auto& [key, s] : latest) {
        auto& p = prev[key];
        const double dt = s.elapsed_s - p.second;
        const double rate = dt > 0 ? (s.scans_out - p.first) / dt : 0;
        p = {s.scans_out, s.elapsed_s};
        std::printf("%-16s %-12s %-10s %12.0f %12llu %10llu %10llu %4u/%-4u %9.1f %9.1f\n", s.pipeline, s.node,
                    s.plugin, rate, static_cast<unsigned long long>(s.scans_out),
                    static_cast<unsigned long long>(s.dropped_scans), static_cast<unsigned long long>(s.gap_scans),
                    s.queue_hwm, s.queue_capacity, s.latency_p50_ns / 1e3, s.latency_p99_ns / 1e3);
      }
      std::fflush(stdout);
      if (a.timeout_s > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > a.timeout_s)
        break;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strainflow monitor: %s\n", e.what());
    return 1;
  }
}

struct StatsPublisher::Impl {
  std::string pipeline;
  dds::Endpoint ep;
  Impl(const std::string& name, uint32_t domain, const std::string& partition, const dds::QosSpec& q)
      : pipeline(name), ep(domain, partition, dds::Topic::kStats, q, true) {}
};

StatsPublisher::StatsPublisher(const std::string& pipeline, uint32_t domain, const std::string& partition) {
  dds::QosSpec q;
  q.profile = "sensor";
  impl_ = std::make_unique<Impl>(pipeline, domain, partition, q);
}
StatsPublisher::~StatsPublisher() = default;

void StatsPublisher::publish(const RunSnapshot& s) {
  for (const auto& n : s.nodes) {
    strainflow_NodeStats m{};
    std::snprintf(m.pipeline, sizeof m.pipeline, "%s", impl_->pipeline.c_str());
    std::snprintf(m.node, sizeof m.node, "%s", n.name.c_str());
    std::snprintf(m.plugin, sizeof m.plugin, "%s", n.plugin.c_str());
    std::snprintf(m.kind, sizeof m.kind, "%s", n.kind.c_str());
    m.elapsed_s = s.elapsed_s;
    m.scans_in = n.scans_in;
    m.scans_out = n.scans_out;
    m.dropped_scans = n.dropped_scans;
    m.gap_scans = n.gap_scans;
    m.queue_hwm = static_cast<uint32_t>(n.queue_hwm);
    m.queue_capacity = static_cast<uint32_t>(n.queue_capacity);
    m.busy_fraction = n.busy_fraction;
    m.latency_p50_ns = n.lat_p50_ns;
    m.latency_p99_ns = n.lat_p99_ns;
    m.latency_max_ns = n.lat_max_ns;
    dds_write(impl_->ep.entity(), &m);  // best effort: a lost statistics sample is replaced by the next
  }
  // In case a dds sink turned on write batching for the domain.
  dds_write_flush(impl_->ep.entity());
}

}  // namespace sf
