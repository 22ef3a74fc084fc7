// SPDX-License-Identifier: Apache-2.0
// view sink: the arm live in a browser, and the same stream for Foxglove,
// Lichtblick and PlotJuggler (foxglove.websocket.v1), with Prometheus
// /metrics, from one port. The pipeline's thread only copies the scans it
// keeps into a batch and hands full batches to the server's thread through
// a lock-free ring: it never waits for a viewer.
#include <arpa/inet.h>
#include <dlfcn.h>
#include <unistd.h>

#include <strainflow/version.h>
#include <strainflow/channel_roles.hpp>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>

#include "admission.hpp"
#include "encode.hpp"
#include "feed.hpp"
#include "server.hpp"

#ifndef STRAINFLOW_VIEW_INSTALL_ROOT
#define STRAINFLOW_VIEW_INSTALL_ROOT ""
#endif

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_int("port", "", "8765", 0, 65535, "TCP port of the page, the WebSocket and /metrics (0: any free port)"),
    sf_param_desc{"bind", SF_PARAM_STRING, "", "127.0.0.1", 0, 0, nullptr,
                  "address to listen on; other than loopback only when given (0.0.0.0: every interface)", 0},
    sf::param_double("rate_hz", "Hz", "50", 0.1, 1000, "messages per second on each channel"),
    sf::param_int("scans_per_message", "", "10", 1, 1000, "scans each message carries at most (evenly spaced)"),
    sf::param_int("client_queue", "", "256", 4, 65536, "messages queued per client; a slow client loses the oldest"),
    sf::param_int("max_clients", "", "64", 1, 1024, "WebSocket clients at once; more are refused (HTTP 503)"),
    sf::param_int("max_frame_kib", "KiB", "64", 1, 16384, "largest message a client may send; larger closes it (1009)"),
    sf::param_int("max_connections", "", "256", 2, 65536,
                  "TCP connections at once, HTTP and WebSocket (at least max_clients); more are closed at once"),
    sf::param_double("request_timeout_s", "s", "10", 0.1, 3600,
                     "a request's headers and body, or a reply, must pass within this; an idle keep-alive closes"),
    sf::param_list("allow_hosts", "",
                   "more names the view answers to in a request's Host (a rig's DNS name); its own addresses always"),
    sf::param_list("allow_origins", "",
                   "more page origins that may connect (https://app.foxglove.dev); the view's own page always"),
    sf::param_double("scene_scale", "", "20", 0, 1e6, "deflection magnification in the Foxglove scene (/scene)"),
    sf_param_desc{"web_root", SF_PARAM_STRING, "", "", 0, 0, nullptr,
                  "folder of the page's files; empty: the installed page", 0},
    sf::param_double("linger_s", "s", "0", 0, 3600,
                     "keep serving (the page, /metrics with the final counters) this long after the run ends"),
    sf_param_desc{"url_file", SF_PARAM_STRING, "", "", 0, 0, nullptr,
                  "write the page's URL here once listening (for scripts, with port 0)", SF_PARAM_OUTPUT_FILE},
};

// The installed page beside this plugin: the build tree's share/ (three
// folders up from lib/strainflow/plugins), else the install prefix's.
std::string find_web_root() {
  namespace fs = std::filesystem;
  std::vector<std::string> candidates;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&find_web_root), &info) && info.dli_fname) {
    std::error_code ec;
    const fs::path so = fs::canonical(info.dli_fname, ec);
    if (!ec) candidates.push_back((so.parent_path() / "../../../share/strainflow/view").lexically_normal().string());
  }
  if (*STRAINFLOW_VIEW_INSTALL_ROOT) candidates.push_back(STRAINFLOW_VIEW_INSTALL_ROOT);
  for (const auto& c : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(fs::path(c) / "index.html", ec)) return c;
  }
  std::string where;
  for (const auto& c : candidates) where += (where.empty() ? "" : ", ") + c;
  std::fprintf(stderr, "view: the page is not installed (looked in %s); serving the protocol and /metrics only\n",
               where.c_str());
  return "";
}

class View : public sf::Node {
 public:
  static constexpr const char* kHints = "io";  // writes files or sockets: a thread of its own under threads: auto

 public:
  View(const sf::Params& p, const sf_robot& robot)
      : robot_(robot), shape_(std::make_shared<sf::view::ArmShape>(sf::view::ArmShape::of(robot))) {
    inputs_ = {"*"};
    cfg_.port = static_cast<uint16_t>(p.integer("port"));
    cfg_.bind = p.str("bind");
    unsigned char buf[16];
    if (inet_pton(AF_INET, cfg_.bind.c_str(), buf) != 1 && inet_pton(AF_INET6, cfg_.bind.c_str(), buf) != 1)
      throw sf::ParamError("bind", "'" + cfg_.bind + "' is not an IPv4 or IPv6 address (127.0.0.1, 0.0.0.0, ::1)");
    rate_hz_ = p.num("rate_hz");
    per_message_ = static_cast<size_t>(p.integer("scans_per_message"));
    cfg_.client_queue = static_cast<size_t>(p.integer("client_queue"));
    cfg_.max_clients = static_cast<size_t>(p.integer("max_clients"));
    cfg_.max_frame = static_cast<size_t>(p.integer("max_frame_kib")) * 1024;
    cfg_.max_connections = static_cast<size_t>(p.integer("max_connections"));
    if (cfg_.max_connections < cfg_.max_clients)
      throw sf::ParamError("max_connections", std::to_string(cfg_.max_connections) + " is below max_clients " +
                                                  std::to_string(cfg_.max_clients) + ": every client is a connection");
    // Descriptors for every connection admitted and the rest of the run,
    // checked before it runs (a flood must not leave a sink without one).
    if (const std::string why = sf::view::ensure_descriptors(cfg_.max_connections); !why.empty())
      throw sf::ParamError("max_connections", why);
    cfg_.request_timeout_ms = static_cast<int>(p.num("request_timeout_s") * 1000);
    cfg_.allow_hosts = p.list("allow_hosts");
    cfg_.allow_origins = p.list("allow_origins");
    cfg_.scene_scale = p.num("scene_scale");
    cfg_.web_root = p.str("web_root");
    linger_s_ = p.num("linger_s");
    url_file_ = p.str("url_file");
    batch_period_ns_ = static_cast<int64_t>(1e9 / rate_hz_);
    keep_period_ns_ = batch_period_ns_ / static_cast<int64_t>(per_message_);
  }

  ~View() override {
    if (server_ && linger_s_ > 0) std::this_thread::sleep_for(std::chrono::duration<double>(linger_s_));
    server_.reset();
  }

  void bind(const sf_binding& b) override {
    namespace ch = sf::channels;
    Node::bind(b);
    layout_ = sf::view::Layout{};
    auto col_of = [&](const std::string& name) -> int32_t {
      for (uint32_t i = 0; i < b.n_visible; ++i)
        if (name == b.visible_names[i]) return b.visible_cols[i];
      return -1;
    };
    auto keep = [&](const std::string& name) -> int {
      for (size_t k = 0; k < layout_.names.size(); ++k)
        if (layout_.names[k] == name) return static_cast<int>(k);
      layout_.names.push_back(name);
      layout_.cols.push_back(col_of(name));
      return static_cast<int>(layout_.names.size() - 1);
    };
    // A group is shown only when all of its channels are visible.
    auto group = [&](const std::vector<std::string>& names, std::vector<int>& out) {
      for (const auto& n : names)
        if (col_of(n) < 0) return;
      for (const auto& n : names) out.push_back(keep(n));
    };
    group(ch::eecp_outputs(), layout_.eecp);
    group(ch::all_tips(robot_), layout_.tips);
    const std::vector<std::string> joints = sf::joint_channels(robot_);
    group(joints, layout_.joints);
    if (!layout_.joints.empty())
      for (const auto& j : joints) layout_.joint_units.push_back(ch::joint_unit(j, &robot_));
    // The chain's joint positions, in the base link's frame.
    group(ch::joint_positions(robot_), layout_.chain);
    layout_.shape = shape_;
    layout_.frame = robot_.base_link;
    layout_.z_up = !sf::y_up(robot_);
    for (const auto& s : ch::all_strains(robot_))
      if (col_of(s) >= 0) layout_.strains.push_back(keep(s));
    layout_.flag_cols.assign(b.visible_flag_cols, b.visible_flag_cols + b.n_visible_flags);
    feed_ = std::make_unique<sf::view::Feed>(32, per_message_, std::max<size_t>(1, layout_.width()));
  }

  void start() override {
    if (server_) return;
    cfg_.web_root = cfg_.web_root.empty() ? find_web_root() : cfg_.web_root;
    cfg_.name = std::string("strainflow ") + STRAINFLOW_VERSION_STRING + " view";
    cfg_.metadata["strainflow.version"] = STRAINFLOW_VERSION_STRING;
    cfg_.metadata["strainflow.rate_hz"] = std::to_string(rate_hz_);
    server_ = std::make_unique<sf::view::Server>(cfg_, layout_, *feed_, &binding_);
    server_->start();
    const std::string url = server_->url();
    std::string ws = url;
    ws.replace(0, 4, "ws");
    std::fprintf(stderr, "view: open %s  (Foxglove, Lichtblick, PlotJuggler: %s, %s)\n", url.c_str(), ws.c_str(),
                 "foxglove.websocket.v1");
    if (!url_file_.empty()) {
      std::ofstream f(url_file_);
      f << url << "\n";
      if (!f) throw std::runtime_error("url_file: cannot write '" + url_file_ + "'");
    }
  }

  int process(sf_block& b) override {
    sf::view::Batch* cur = &feed_->current();
    const size_t w = layout_.width();
    const size_t cap = feed_->scans_per_batch();
    for (uint32_t i = 0; i < b.n; ++i) {
      const int64_t t = b.t_ns[i];
      if (t + batch_period_ns_ < next_keep_) next_keep_ = t;  // the clock went back: start again
      if (t < next_keep_) continue;
      next_keep_ = t + keep_period_ns_;
      if (cur->n > 0 && (cur->n == cap || t - batch_start_ >= batch_period_ns_)) {
        feed_->publish();
        cur = &feed_->current();
      }
      if (cur->n == 0) batch_start_ = t;
      const uint32_t k = cur->n++;
      cur->seq[k] = b.seq[i];
      cur->t_ns[k] = t;
      uint32_t f = 0;
      for (int32_t fc : layout_.flag_cols) f |= b.flags[static_cast<size_t>(fc) * b.capacity + i];
      cur->flags[k] = f;
      double* row = &cur->v[k * w];
      for (size_t c = 0; c < w; ++c) row[c] = b.data[static_cast<size_t>(layout_.cols[c]) * b.capacity + i];
    }
    return SF_OK;
  }

  void stop() override {
    if (feed_ && feed_->current().n > 0) feed_->publish();
  }

 private:
  sf_robot robot_;
  std::shared_ptr<const sf::view::ArmShape> shape_;  // what draws the arm
  sf::view::ServerConfig cfg_;
  double rate_hz_ = 50, linger_s_ = 0;
  size_t per_message_ = 10;
  std::string url_file_;
  int64_t batch_period_ns_ = 20'000'000, keep_period_ns_ = 2'000'000;
  int64_t next_keep_ = INT64_MIN, batch_start_ = 0;
  sf::view::Layout layout_;
  std::unique_ptr<sf::view::Feed> feed_;
  std::unique_ptr<sf::view::Server> server_;
};

}  // namespace

STRAINFLOW_PLUGIN(
    View, SF_KIND_SINK, "view", "1.0", "sink",
    "live view: a page with the arm in 3-D, Foxglove WebSocket channels and Prometheus /metrics on one port", kParams)
