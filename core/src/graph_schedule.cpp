// SPDX-License-Identifier: Apache-2.0
// Graph step 3's scheduling: which worker thread runs each node.
//
// A node gets an input queue and starts a worker of its own (a "head") when
// it must: it is the driver, its producer has several consumers, its input
// edge drops (`policy: drop`) or says `{thread: new}`. Otherwise it may be
// fused: run on its producer's worker, the block handed from one process()
// to the next with no queue between them. `threads:` chooses:
//   per-node  every node a worker (a queue on every edge);
//   auto      also the driver alone (it waits in read) and every node with
//             the "io" hint (files, sockets) on a worker of its own;
//   N         at most N workers: the heads that must be, then the longest
//             runs split (after the driver first) until there are N.
// With auto, the run behind the driver's consumer is also marked for the
// engine's balancing (engine.cpp): the cut between the driver's worker and
// that run moves at run time by what each node is measured to cost.
// Then the real-time settings of each worker, from its nodes' `cpu:` and
// `priority:`, checked against what this process may do.
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <set>

#include "graph.hpp"

namespace sf {

namespace {

bool has_hint(const NodePlan& n, const char* hint) {
  const char* h = n.lib ? n.lib->desc().hints : nullptr;
  if (!h) return false;
  const std::string all = std::string(",") + h + ",";
  return all.find(std::string(",") + hint + ",") != std::string::npos;
}

// The CPUs this process may run on.
std::set<int> allowed_cpus() {
  std::set<int> out;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0)
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &set)) out.insert(c);
  return out;
}

std::string cpu_list(const std::set<int>& s) {
  std::string o;
  for (int c : s) o += (o.empty() ? "" : ",") + std::to_string(c);
  return o;
}

void parse_rt_keys(const GraphDesc& g, GraphPlan& plan, bool machine_checks) {
  const Source& src = g.src;
  const std::set<int> allowed = allowed_cpus();
  for (auto& n : plan.nodes) {
    const Value& body = *g.node(n.name).body;
    const std::string np = "nodes." + n.name;
    if (const Value& c = body["cpu"]; c.defined()) {
      std::vector<const Value*> items;
      if (c.is_list())
        for (size_t i = 0; i < c.size(); ++i) items.push_back(&c[i]);
      else
        items.push_back(&c);
      if (items.empty()) src.fail(c, np + ".cpu", "expected a CPU number or a list of them, found an empty list");
      for (const Value* v : items) {
        const long long k = value_integer(src, *v, np + ".cpu");
        if (k < 0 || !allowed.count(static_cast<int>(k)))
          src.fail(*v, np + ".cpu",
                   "CPU " + v->text + " is not one this process may run on (allowed: " + cpu_list(allowed) + ")");
        n.cpus.push_back(static_cast<int>(k));
      }
      std::sort(n.cpus.begin(), n.cpus.end());
      n.cpus.erase(std::unique(n.cpus.begin(), n.cpus.end()), n.cpus.end());
    }
    if (const Value& p = body["priority"]; p.defined()) {
      const std::string v = value_string(src, p, np + ".priority");
      const int lo = sched_get_priority_min(SCHED_FIFO), hi = sched_get_priority_max(SCHED_FIFO);
      long long prio = 0;
      if (v.rfind("fifo:", 0) != 0 || !parse_integer(v.substr(5), prio) || prio < lo || prio > hi)
        src.fail(
            p, np + ".priority",
            "expected fifo:N with N in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], found '" + v + "'");
      // Whether this process may: try it on this thread, and put it back.
      sched_param want{};
      want.sched_priority = static_cast<int>(prio);
      sched_param was{};
      const int was_policy = sched_getscheduler(0);
      sched_getparam(0, &was);
      if (machine_checks && sched_setscheduler(0, SCHED_FIFO, &want) != 0) {
        const int e = errno;
        rlimit rl{};
        getrlimit(RLIMIT_RTPRIO, &rl);
        src.fail(p, np + ".priority",
                 "SCHED_FIFO priority " + std::to_string(prio) + " is not allowed here (" + std::strerror(e) +
                     "): it needs root or CAP_SYS_NICE, or an RLIMIT_RTPRIO (ulimit -r, now " +
                     (rl.rlim_cur == RLIM_INFINITY ? std::string("unlimited") : std::to_string(rl.rlim_cur)) +
                     ") of at least " + std::to_string(prio) + ", and a cgroup with real-time time");
      }
      sched_setscheduler(0, was_policy, &was);
      n.fifo_priority = static_cast<int>(prio);
    }
  }
}

// Where a head must be, whatever `threads` says; the reason, or "".
std::string must_head(const GraphPlan& plan, size_t i) {
  const NodePlan& n = plan.nodes[i];
  if (n.input < 0) return "the driver";
  if (plan.nodes[n.input].consumers.size() > 1) return "its input has several consumers";
  if (n.in_policy == EdgePolicy::kDrop) return "its input edge drops";
  if (n.new_thread) return "its input edge says {thread: new}";
  return "";
}

// Which nodes head a worker of their own: those that must, and what
// `threads:` adds (auto: the driver's consumer and "io" nodes; N: the
// longest runs split until there are N workers).
std::vector<bool> choose_heads(const GraphDesc& g, const GraphPlan& plan) {
  using Mode = Threads::Mode;
  const size_t nn = plan.nodes.size();
  std::vector<bool> head(nn, false);
  size_t heads = 0;
  for (size_t i = 0; i < nn; ++i) {
    const bool must = !must_head(plan, i).empty();
    if (g.threads.is(Mode::kPerNode))
      head[i] = true;
    else if (g.threads.is(Mode::kAuto))
      head[i] = must || plan.nodes[i].input == 0 || has_hint(plan.nodes[i], "io");
    else
      head[i] = must;
    heads += head[i];
  }
  if (!g.threads.is(Mode::kCount)) return head;
  const size_t want = static_cast<size_t>(g.threads.count);
  if (heads > want) {
    std::string why;
    for (size_t i = 0; i < nn; ++i)
      if (head[i]) why += (why.empty() ? "" : "; ") + plan.nodes[i].name + ": " + must_head(plan, i);
    g.src.fail(
        g.root["threads"], "threads",
        "this graph needs at least " + std::to_string(heads) + " threads, not " + g.threads.text() + " (" + why + ")");
  }
  // A head's run: it and the nodes fused behind it, in order.
  const auto run_of = [&](size_t i) {
    std::vector<size_t> run{i};
    for (;;) {
      const NodePlan& last = plan.nodes[run.back()];
      if (last.consumers.size() != 1 || head[last.consumers[0]]) return run;
      run.push_back(static_cast<size_t>(last.consumers[0]));
    }
  };
  // Split the longest run (the driver's at the driver) until N.
  while (heads < want) {
    std::vector<size_t> best;
    for (size_t i = 0; i < nn; ++i)
      if (head[i])
        if (const auto r = run_of(i); r.size() > std::max<size_t>(1, best.size())) best = r;
    if (best.empty()) break;  // every run is one node: fewer nodes than threads
    head[best[plan.nodes[best[0]].input < 0 ? 1 : best.size() / 2]] = true;
    ++heads;
  }
  return head;
}

// auto: the run behind the driver, when the driver feeds one node that is
// a head only because it follows the driver, it has no "io" hint, and no
// node of it (nor the driver) is pinned or real-time: the cut may move.
std::vector<int> balance_run(const GraphPlan& plan, const std::vector<bool>& head) {
  const size_t nn = plan.nodes.size();
  if (nn <= 2 || plan.nodes[0].consumers.size() != 1) return {};
  const size_t first = static_cast<size_t>(plan.nodes[0].consumers[0]);
  std::vector<int> run{static_cast<int>(first)};
  for (;;) {
    const NodePlan& last = plan.nodes[run.back()];
    if (last.consumers.size() != 1 || head[last.consumers[0]]) break;
    run.push_back(last.consumers[0]);
  }
  bool movable = must_head(plan, first).empty() && !has_hint(plan.nodes[first], "io") && run.size() >= 2 &&
                 plan.nodes[0].cpus.empty() && plan.nodes[0].fifo_priority == 0;
  for (int k : run) movable = movable && plan.nodes[k].cpus.empty() && plan.nodes[k].fifo_priority == 0;
  return movable ? run : std::vector<int>{};
}

// Each worker's settings: its nodes' must agree.
void worker_settings(const GraphDesc& g, GraphPlan& plan) {
  for (auto& w : plan.workers) {
    const NodePlan* cpu_from = nullptr;
    const NodePlan* prio_from = nullptr;
    for (int k : w.nodes) {
      const NodePlan& n = plan.nodes[k];
      const Value& body = *g.node(n.name).body;
      if (!n.cpus.empty()) {
        if (cpu_from && cpu_from->cpus != n.cpus)
          g.src.fail(body["cpu"], "nodes." + n.name + ".cpu",
                     "differs from nodes." + cpu_from->name +
                         ".cpu, which runs on the same thread (give them the "
                         "same CPUs, or put {thread: new} on the edge into " +
                         n.name + ")");
        cpu_from = &n;
        w.cpus = n.cpus;
      }
      if (n.fifo_priority) {
        if (prio_from && prio_from->fifo_priority != n.fifo_priority)
          g.src.fail(body["priority"], "nodes." + n.name + ".priority",
                     "differs from nodes." + prio_from->name + ".priority, which runs on the same thread");
        prio_from = &n;
        w.fifo_priority = n.fifo_priority;
      }
    }
  }
}

}  // namespace

void schedule_graph(const GraphDesc& g, GraphPlan& plan, const LoadOptions& opts) {
  plan.threads = g.threads;
  plan.lock_memory = g.lock_memory;
  parse_rt_keys(g, plan, opts.machine_checks);
  const std::vector<bool> head = choose_heads(g, plan);
  // Fused nodes follow their producer directly in the topological order
  // (a single consumer is visited right after it, breadth first).
  plan.workers.clear();
  for (size_t i = 0; i < plan.nodes.size(); ++i) {
    NodePlan& n = plan.nodes[i];
    n.fused = !head[i];
    if (n.fused) {
      n.worker = plan.nodes[n.input].worker;
    } else {
      n.worker = static_cast<int>(plan.workers.size());
      plan.workers.emplace_back();
    }
    plan.workers[n.worker].nodes.push_back(static_cast<int>(i));
  }
  plan.balance_run = g.threads.is(Threads::Mode::kAuto) ? balance_run(plan, head) : std::vector<int>{};
  worker_settings(g, plan);
  if (plan.lock_memory) {
    rlimit rl{};
    getrlimit(RLIMIT_MEMLOCK, &rl);
    const bool root = geteuid() == 0;
    if (opts.machine_checks && !root && rl.rlim_cur != RLIM_INFINITY && rl.rlim_cur < plan.pool_bytes + (64u << 20))
      g.src.fail(g.root["lock_memory"], "lock_memory",
                 "mlockall needs more than RLIMIT_MEMLOCK allows (ulimit -l: " + std::to_string(rl.rlim_cur / 1024) +
                     " KiB; the block pool alone is " + std::to_string(plan.pool_bytes >> 20) +
                     " MiB): raise it, or run with CAP_IPC_LOCK");
  }
}

}  // namespace sf
