// SPDX-License-Identifier: Apache-2.0
// The view server: the acceptor, the feed's batches encoded once and fanned
// out to every subscribed client, the statistics timer, and start and stop.
#include "server.hpp"

#include <strainflow/plugin.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "server_impl.hpp"

namespace sf::view {

using json = nlohmann::json;

void Server::Impl::do_accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket s) {
    if (stopping) return;
    if (ec == net::error::no_descriptors || ec.value() == ENFILE) {
      // Out of descriptors: the connection waits in the backlog; accepting
      // again at once would spin a core on the same error.
      counters.accept_waits++;
      accept_timer.expires_after(std::chrono::milliseconds(100));
      accept_timer.async_wait([this](beast::error_code e) {
        if (!e && !stopping) do_accept();
      });
      return;
    }
    if (!ec && counters.connections_open >= cfg.max_connections) {
      counters.refused++;  // closed at once: every connection holds a descriptor
      beast::error_code ignored;
      s.close(ignored);
    } else if (!ec) {
      serve_http(std::move(s), *this);
    }
    do_accept();
  });
}

void Server::Impl::remove(Client* s) {
  for (size_t i = 0; i < sessions.size(); ++i)
    if (sessions[i].get() == s) {
      sessions.erase(sessions.begin() + static_cast<long>(i));
      return;
    }
}

void Server::Impl::fan_out(Channel c, const std::shared_ptr<const std::string>& payload, uint64_t stamp) {
  for (auto& s : sessions) {
    const int64_t sub = s->subscription(c);
    if (sub >= 0) s->send_data(static_cast<uint32_t>(sub), stamp, payload);
  }
}

void Server::Impl::poll() {
  uint32_t slot;
  while (const Batch* b = feed.take(slot)) {
    if (b->n > 0) {
      const uint64_t stamp = static_cast<uint64_t>(b->t_ns[b->n - 1] + clock.mono_to_epoch_ns);
      for (Channel c : channels) {
        if (c == kStats || subscribers[c] <= 0) continue;
        auto payload = std::make_shared<const std::string>(encode(c, layout, *b, clock, cfg.scene_scale));
        fan_out(c, payload, stamp);
      }
    }
    feed.release(slot);
  }
  counters.batches_lost = feed.lost_batches();
  if (stopping) return;
  poll_timer.expires_after(std::chrono::milliseconds(cfg.poll_ms));
  poll_timer.async_wait([this](beast::error_code ec) {
    if (!ec) poll();
  });
}

// The run's statistics now, and the view's counters brought up to date.
void Server::Impl::gather(sf_run_stats& run, std::vector<sf_node_stats>& nodes) {
  run = sf_run_stats{};
  if (binding) sf::run_stats(*binding, run, nodes);
  counters.clients = sessions.size();
  counters.batches_lost = feed.lost_batches();
}

std::string Server::Impl::stats_payload() {
  sf_run_stats run;
  std::vector<sf_node_stats> nodes;
  gather(run, nodes);
  return stats_json(run, nodes, counters, clock, sf::mono_ns());
}

std::string Server::Impl::metrics() {
  sf_run_stats run;
  std::vector<sf_node_stats> nodes;
  gather(run, nodes);
  return metrics_text(run, nodes, counters);
}

void Server::Impl::stats_tick() {
  if (subscribers[kStats] > 0) {
    auto payload = std::make_shared<const std::string>(stats_payload());
    fan_out(kStats, payload, static_cast<uint64_t>(sf::mono_ns() + clock.mono_to_epoch_ns));
  }
  for (auto& s : sessions) s->report_drops();
  if (stopping) return;
  stats_timer.expires_after(std::chrono::milliseconds(cfg.stats_ms));
  stats_timer.async_wait([this](beast::error_code ec) {
    if (!ec) stats_tick();
  });
}

void Server::Impl::shutdown() {
  // The last batches and the final statistics first, then goodbye.
  poll();
  stats_tick();
  stopping = true;
  beast::error_code ec;
  acceptor.close(ec);
  poll_timer.cancel();
  stats_timer.cancel();
  accept_timer.cancel();
  for (auto& s : sessions) s->close();
  stop_timer.expires_after(std::chrono::milliseconds(300));
  stop_timer.async_wait([this](beast::error_code) { ioc.stop(); });
}

Server::Server(ServerConfig cfg, const Layout& layout, Feed& feed, const sf_binding* binding)
    : impl_(std::make_unique<Impl>(std::move(cfg), layout, feed, binding)) {}

Server::~Server() { stop(); }

std::string Server::url() const {
  const std::string host = impl_->cfg.bind == "0.0.0.0" || impl_->cfg.bind == "::" ? "localhost" : impl_->cfg.bind;
  const bool v6 = host.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(bound_port_) + "/";
}

void Server::start() {
  Impl& s = *impl_;
  s.files = load_files(s.cfg.web_root);
  s.clock.mono_to_epoch_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count() -
      sf::mono_ns();
  s.channels = available_channels(s.layout);
  json info{{"op", "serverInfo"},
            {"name", s.cfg.name},
            {"capabilities", json::array()},
            {"sessionId", std::to_string(s.clock.mono_to_epoch_ns + sf::mono_ns())}};
  info["metadata"] = json::object();
  for (const auto& [k, v] : s.cfg.metadata) info["metadata"][k] = v;
  s.server_info = info.dump();
  json adv{{"op", "advertise"}, {"channels", json::array()}};
  for (Channel c : s.channels)
    adv["channels"].push_back({{"id", static_cast<int>(c) + 1},
                               {"topic", kChannelInfo[c].topic},
                               {"encoding", "json"},
                               {"schemaName", kChannelInfo[c].schema_name},
                               {"schema", schema_for(c, s.layout)},
                               {"schemaEncoding", "jsonschema"}});
  s.advertise = adv.dump();

  const std::string where = s.cfg.bind + ":" + std::to_string(s.cfg.port);
  beast::error_code ec;
  const auto addr = net::ip::make_address(s.cfg.bind, ec);
  if (ec) throw std::runtime_error("bind: '" + s.cfg.bind + "' is not an IP address");
  const tcp::endpoint ep(addr, s.cfg.port);
  s.acceptor.open(ep.protocol(), ec);
  if (!ec) s.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(ep, ec);
  if (!ec) s.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
  bound_port_ = s.acceptor.local_endpoint().port();
  s.admission.emplace(s.cfg.bind, bound_port_, s.cfg.allow_hosts, s.cfg.allow_origins);
  s.do_accept();
  s.poll();
  s.stats_tick();
  running_ = true;
  thread_ = std::thread([this] { impl_->ioc.run(); });
}

void Server::stop() {
  if (!running_) return;
  running_ = false;
  net::post(impl_->ioc, [this] { impl_->shutdown(); });
  thread_.join();
  impl_->sessions.clear();
}

}  // namespace sf::view
