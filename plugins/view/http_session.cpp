// SPDX-License-Identifier: Apache-2.0
// The view's HTTP side: the page's files from memory, /metrics and
// /stats.json, Host and Origin admission, and the upgrade to a WebSocket.
#include <sys/stat.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "server_impl.hpp"

namespace sf::view {
namespace {

const char* content_type(const std::string& path) {
  auto ends = [&](const char* s) {
    const size_t n = std::strlen(s);
    return path.size() >= n && path.compare(path.size() - n, n, s) == 0;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js") || ends(".mjs")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".png")) return "image/png";
  if (ends(".svg")) return "image/svg+xml";
  if (ends(".json")) return "application/json";
  return "application/octet-stream";
}

bool offers_subprotocol(beast::string_view header) {
  std::string h(header);
  size_t p = 0;
  while (p <= h.size()) {
    size_t c = h.find(',', p);
    if (c == std::string::npos) c = h.size();
    std::string tok = h.substr(p, c - p);
    const size_t a = tok.find_first_not_of(" \t"), b = tok.find_last_not_of(" \t");
    if (a != std::string::npos && tok.substr(a, b - a + 1) == kSubprotocol) return true;
    p = c + 1;
  }
  return false;
}

// One HTTP connection: files, /metrics, or the upgrade to a WebSocket.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& s, Server::Impl& srv)
      : stream_(std::move(s)), slot_(srv.counters.connections_open), srv_(srv) {}
  void run() { do_read(); }

 private:
  void do_read() {
    parser_.emplace();
    parser_->header_limit(8 * 1024);
    parser_->body_limit(16 * 1024);
    // Headers that never finish, or an idle keep-alive: closed after this.
    stream_.expires_after(std::chrono::milliseconds(srv_.cfg.request_timeout_ms));
    http::async_read(stream_, buf_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, size_t) { self->on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) {
      if (ec != http::error::end_of_stream && ec != beast::error::timeout && ec != net::error::operation_aborted)
        srv_.counters.refused++;
      beast::error_code ignored;
      stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
      return;
    }
    http::request<http::string_body> req = parser_->release();
    if (const std::string why =
            srv_.admission->refuse(std::string(req[http::field::host]), std::string(req[http::field::origin]));
        !why.empty()) {
      srv_.counters.refused++;
      return reply(req, http::status::forbidden, "text/plain", "strainflow view: " + why + "\n", false);
    }
    if (websocket::is_upgrade(req)) {
      if (!offers_subprotocol(req[http::field::sec_websocket_protocol]))
        return reply(req, http::status::bad_request, "text/plain",
                     std::string("this server speaks the WebSocket subprotocol ") + kSubprotocol + " only\n", false);
      // A client must wait for the 101 before it sends frames (RFC 6455 4.1):
      // refuse one that did not rather than lose what it sent.
      if (buf_.size() > 0) {
        srv_.counters.refused++;
        return reply(req, http::status::bad_request, "text/plain",
                     "data sent before the WebSocket handshake was answered\n", false);
      }
      if (srv_.stopping) return reply(req, http::status::service_unavailable, "text/plain", "stopping\n", false);
      if (srv_.sessions.size() >= srv_.cfg.max_clients) {
        srv_.counters.refused++;
        return reply(req, http::status::service_unavailable, "text/plain",
                     "too many viewers (max_clients " + std::to_string(srv_.cfg.max_clients) + ")\n", false);
      }
      stream_.expires_never();
      open_websocket(stream_.release_socket(), std::move(slot_), srv_, std::move(req));
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head)
      return reply(req, http::status::method_not_allowed, "text/plain", "GET only\n", req.keep_alive());
    std::string path(req.target());
    const size_t q = path.find('?');
    if (q != std::string::npos) path.resize(q);
    if (path == "/metrics")
      return reply(req, http::status::ok, "text/plain; version=0.0.4; charset=utf-8", srv_.metrics(), req.keep_alive());
    if (path == "/stats.json")
      return reply(req, http::status::ok, "application/json", srv_.stats_payload(), req.keep_alive());
    if (path == "/") path = "/index.html";
    auto it = srv_.files.find(path);
    if (it == srv_.files.end()) {
      if (path == "/index.html")
        return reply(req, http::status::ok, "text/html; charset=utf-8",
                     "<!doctype html><title>strainflow view</title><p>The page's files are not installed "
                     "(web_root is empty); the Foxglove WebSocket protocol and <a href=/metrics>/metrics</a> work.\n",
                     req.keep_alive());
      return reply(req, http::status::not_found, "text/plain", "not found\n", req.keep_alive());
    }
    reply(req, http::status::ok, it->second.type, it->second.body, req.keep_alive());
  }

  void reply(const http::request<http::string_body>& req, http::status st, const std::string& type, std::string body,
             bool keep) {
    auto res = std::make_shared<http::response<http::string_body>>(st, req.version());
    res->set(http::field::server, "strainflow-view");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-cache");
    res->keep_alive(keep);
    if (req.method() != http::verb::head) res->body() = std::move(body);
    res->prepare_payload();
    stream_.expires_after(std::chrono::milliseconds(srv_.cfg.request_timeout_ms));  // a client that does not read
    http::async_write(stream_, *res, [self = shared_from_this(), res, keep](beast::error_code ec, size_t) {
      if (!ec && keep) return self->do_read();
      beast::error_code ignored;
      self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    });
  }

  beast::tcp_stream stream_;
  Slot slot_;
  Server::Impl& srv_;
  beast::flat_buffer buf_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

// The server answers only for these paths, so no request can reach
// outside them.
std::map<std::string, File> load_files(const std::string& root) {
  namespace fs = std::filesystem;
  std::map<std::string, File> out;
  if (root.empty()) return out;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw std::runtime_error("web_root '" + root + "' is not a folder");
  uint64_t total = 0;
  for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it.depth() > 4) it.disable_recursion_pending();
    if (!it->is_regular_file(ec) || it->is_symlink(ec)) continue;
    const uint64_t size = it->file_size(ec);
    if (ec || size > (16u << 20) || total + size > (64u << 20)) continue;
    std::ifstream f(it->path(), std::ios::binary);
    std::ostringstream s;
    s << f.rdbuf();
    const std::string rel = "/" + fs::relative(it->path(), root, ec).generic_string();
    total += size;
    out[rel] = File{s.str(), content_type(rel)};
  }
  return out;
}

void serve_http(tcp::socket&& s, Server::Impl& srv) { std::make_shared<HttpSession>(std::move(s), srv)->run(); }

}  // namespace sf::view
