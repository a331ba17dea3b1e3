// Boost.Beast HTTP + WebSocket server of the console (see web_server.hpp). Everything runs on
// one I/O thread; the public send functions post onto it, so sessions need no locks of their
// own. Only the client table is shared with other threads (under a mutex).
#include "lamina/console/web_server.hpp"

#include <atomic>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "lamina/core/errors.hpp"

namespace lamina::console {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
namespace fs = std::filesystem;

std::string content_type_for(const std::string& path) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".png", "image/png"},
      {".svg", "image/svg+xml"},
      {".ico", "image/x-icon"},
      {".wasm", "application/wasm"}};
  const auto ext = fs::path(path).extension().string();
  const auto it = types.find(ext);
  return it == types.end() ? "application/octet-stream" : it->second;
}

std::string resolve_target(const std::vector<Mount>& mounts, const std::string& raw_target) {
  std::string target = raw_target.substr(0, raw_target.find_first_of("?#"));
  if (target.empty() || target[0] != '/') return "";
  if (target == "/") target = "/index.html";
  if (target.find('\0') != std::string::npos || target.find('\\') != std::string::npos) return "";
  // No parent steps and no hidden files anywhere in the path ('.' starts every such segment).
  for (std::size_t i = 0; i < target.size(); ++i) {
    if (target[i] == '/' && i + 1 < target.size() && target[i + 1] == '.') return "";
  }
  // The longest matching prefix wins ("/vendor/three/" before "/").
  const Mount* best = nullptr;
  for (const auto& m : mounts) {
    if (target.compare(0, m.url_prefix.size(), m.url_prefix) == 0 &&
        (!best || m.url_prefix.size() > best->url_prefix.size())) {
      best = &m;
    }
  }
  if (!best) return "";
  std::error_code ec;
  const fs::path root = fs::canonical(best->directory, ec);
  if (ec) return "";
  const fs::path file = fs::weakly_canonical(root / target.substr(best->url_prefix.size()), ec);
  if (ec) return "";
  // A symlink must not lead out of the mount.
  const auto rel = file.lexically_relative(root);
  if (rel.empty() || rel.begin()->string() == "..") return "";
  if (!fs::is_regular_file(file, ec)) return "";
  return file.string();
}

namespace {

struct Frame {
  WebServer::Payload data;
  bool binary = false;
  bool droppable = false;
};

}  // namespace

class WsSession;

struct WebServer::Impl : std::enable_shared_from_this<WebServer::Impl> {
  WebServerOptions options;
  Handlers handlers;
  asio::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  std::thread thread;
  std::atomic<bool> stopped{false};
  std::atomic<ClientId> next_id{1};
  mutable std::mutex clients_mutex;
  std::map<ClientId, std::weak_ptr<WsSession>> clients;
  std::uint16_t bound_port = 0;

  void accept();
  void post_to(ClientId id, Frame f);
  void post_all(Frame f);
  void remove(ClientId id) {
    bool removed = false;
    {
      std::lock_guard<std::mutex> lock(clients_mutex);
      removed = clients.erase(id) > 0;
    }
    if (removed && handlers.on_close) handlers.on_close(id);
  }
};

// One browser on /ws. Reads text messages and hands them to the handlers; writes queued frames
// one at a time (Beast allows one outstanding write per stream).
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket socket, std::shared_ptr<WebServer::Impl> server, WebServer::ClientId id)
      : ws_(std::move(socket)), server_(std::move(server)), id_(id) {}

  void run(http::request<http::string_body> request) {
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.read_message_max(server_->options.max_message_bytes);
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      self->open_ = true;
      {
        std::lock_guard<std::mutex> lock(self->server_->clients_mutex);
        self->server_->clients[self->id_] = self;
      }
      if (self->server_->handlers.on_open) self->server_->handlers.on_open(self->id_);
      self->read();
      self->write_next();
    });
  }

  void enqueue(Frame f) {
    if (closing_) return;
    if (f.droppable) {
      std::size_t droppable = 0;
      for (const auto& q : queue_) droppable += q.droppable ? 1 : 0;
      if (droppable >= server_->options.max_droppable_queued)
        return;  // telemetry: the next one will do
    }
    queued_bytes_ += f.data->size();
    queue_.push_back(std::move(f));
    if (queued_bytes_ > server_->options.max_queued_bytes) {
      // Drop what can be dropped first, then give up on this client.
      for (auto it = queue_.begin();
           it != queue_.end() && queued_bytes_ > server_->options.max_queued_bytes;) {
        if (it->droppable && !(writing_ && it == queue_.begin())) {
          queued_bytes_ -= it->data->size();
          it = queue_.erase(it);
        } else {
          ++it;
        }
      }
      if (queued_bytes_ > server_->options.max_queued_bytes) {
        close(websocket::close_code::policy_error);
        return;
      }
    }
    if (open_) write_next();
  }

  void close(websocket::close_code code) {
    if (closing_) return;
    closing_ = true;
    if (!open_) return;
    ws_.async_close(
        code, [self = shared_from_this()](beast::error_code) { self->server_->remove(self->id_); });
  }

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->server_->remove(self->id_);
        return;
      }
      if (self->ws_.got_text()) {
        const std::string text = beast::buffers_to_string(self->buffer_.data());
        if (self->server_->handlers.on_text) self->server_->handlers.on_text(self->id_, text);
      } else if (self->server_->handlers.on_text) {
        // The page sends JSON only; a binary message gets the same clear error as bad JSON.
        self->server_->handlers.on_text(self->id_, std::string());
      }
      self->buffer_.consume(self->buffer_.size());
      self->read();
    });
  }

  void write_next() {
    if (writing_ || queue_.empty() || closing_) return;
    writing_ = true;
    const Frame& f = queue_.front();
    ws_.binary(f.binary);
    ws_.async_write(asio::buffer(*f.data),
                    [self = shared_from_this()](beast::error_code ec, std::size_t) {
                      self->writing_ = false;
                      if (!self->queue_.empty()) {
                        self->queued_bytes_ -= self->queue_.front().data->size();
                        self->queue_.pop_front();
                      }
                      if (ec) {
                        self->server_->remove(self->id_);
                        return;
                      }
                      self->write_next();
                    });
  }

  websocket::stream<beast::tcp_stream> ws_;
  std::shared_ptr<WebServer::Impl> server_;
  WebServer::ClientId id_;
  beast::flat_buffer buffer_;
  std::deque<Frame> queue_;
  std::size_t queued_bytes_ = 0;
  bool writing_ = false;
  bool open_ = false;
  bool closing_ = false;
};

namespace {

// One HTTP connection: static files, or the upgrade to WebSocket on the configured path.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket socket, std::shared_ptr<WebServer::Impl> server)
      : stream_(std::move(socket)), server_(std::move(server)) {}

  void run() { read(); }

 private:
  void read() {
    parser_.emplace();
    parser_->body_limit(64 * 1024);
    parser_->header_limit(16 * 1024);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(
        stream_, buffer_, *parser_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
          if (ec) {
            if (ec != http::error::end_of_stream) {
              // A malformed or oversized request: answer 400 once, then close.
              if (ec != beast::error::timeout && ec != asio::error::operation_aborted &&
                  ec != asio::error::connection_reset) {
                self->reply_error(http::status::bad_request, "bad request: " + ec.message() + "\n",
                                  11, false);
                return;
              }
            }
            beast::error_code ignored;
            self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
            return;
          }
          self->handle(self->parser_->release());
        });
  }

  void handle(http::request<http::string_body> req) {
    const std::string target(req.target());
    if (websocket::is_upgrade(req)) {
      if (target.substr(0, target.find('?')) != server_->options.websocket_path) {
        reply_error(http::status::not_found, "no WebSocket at " + target + "\n", req.version(),
                    false);
        return;
      }
      // Another site open in the surgeon's browser may try ws://127.0.0.1:PORT too (cross-site
      // WebSocket hijacking): a browser always names the page's origin, which must be this
      // server's own. Clients that are not browsers send no Origin.
      const auto origin = req.find(http::field::origin);
      if (origin != req.end() &&
          std::string(origin->value()) != "http://" + std::string(req[http::field::host])) {
        reply_error(
            http::status::forbidden,
            "WebSocket from another origin (" + std::string(origin->value()) + ") refused\n",
            req.version(), false);
        return;
      }
      stream_.expires_never();
      const auto id = server_->next_id++;
      std::make_shared<WsSession>(stream_.release_socket(), server_, id)->run(std::move(req));
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      reply_error(http::status::method_not_allowed, "only GET and HEAD\n", req.version(),
                  req.keep_alive());
      return;
    }
    const std::string file = resolve_target(server_->options.mounts, target);
    if (file.empty()) {
      reply_error(http::status::not_found, "not found: " + target + "\n", req.version(),
                  req.keep_alive());
      return;
    }
    std::ifstream in(file, std::ios::binary);
    std::ostringstream body;
    body << in.rdbuf();
    auto res = std::make_shared<http::response<http::string_body>>(http::status::ok, req.version());
    res->set(http::field::server, "lamina-console");
    res->set(http::field::content_type, content_type_for(file));
    res->set(http::field::cache_control, "no-cache");
    res->keep_alive(req.keep_alive());
    if (req.method() == http::verb::get) res->body() = body.str();
    res->prepare_payload();
    if (req.method() == http::verb::head) res->content_length(body.str().size());
    send(res);
  }

  void reply_error(http::status status, const std::string& text, unsigned version,
                   bool keep_alive) {
    auto res = std::make_shared<http::response<http::string_body>>(status, version);
    res->set(http::field::server, "lamina-console");
    res->set(http::field::content_type, "text/plain; charset=utf-8");
    res->keep_alive(keep_alive);
    res->body() = text;
    res->prepare_payload();
    send(res);
  }

  void send(std::shared_ptr<http::response<http::string_body>> res) {
    http::async_write(stream_, *res,
                      [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
                        if (ec || !res->keep_alive()) {
                          beast::error_code ignored;
                          self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                          return;
                        }
                        self->read();
                      });
  }

  beast::tcp_stream stream_;
  std::shared_ptr<WebServer::Impl> server_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

}  // namespace

void WebServer::Impl::accept() {
  acceptor.async_accept([self = shared_from_this()](beast::error_code ec, tcp::socket socket) {
    if (self->stopped) return;
    if (!ec) {
      // Small messages (acks, telemetry) right after one another: Nagle plus the browser's
      // delayed ACK would hold each for ~40 ms.
      beast::error_code ignored;
      socket.set_option(tcp::no_delay(true), ignored);
      std::make_shared<HttpSession>(std::move(socket), self)->run();
    }
    self->accept();
  });
}

void WebServer::Impl::post_to(ClientId id, Frame f) {
  asio::post(ioc, [self = shared_from_this(), id, f = std::move(f)]() mutable {
    std::shared_ptr<WsSession> s;
    {
      std::lock_guard<std::mutex> lock(self->clients_mutex);
      const auto it = self->clients.find(id);
      if (it != self->clients.end()) s = it->second.lock();
    }
    if (s) s->enqueue(std::move(f));
  });
}

void WebServer::Impl::post_all(Frame f) {
  asio::post(ioc, [self = shared_from_this(), f = std::move(f)]() mutable {
    std::vector<std::shared_ptr<WsSession>> all;
    {
      std::lock_guard<std::mutex> lock(self->clients_mutex);
      for (auto& [id, w] : self->clients) {
        if (auto s = w.lock()) all.push_back(std::move(s));
      }
    }
    for (auto& s : all) s->enqueue(f);
  });
}

WebServer::WebServer(WebServerOptions options, Handlers handlers)
    : impl_(std::make_shared<Impl>()) {
  for (const auto& m : options.mounts) {
    if (m.url_prefix.empty() || m.url_prefix.front() != '/' || m.url_prefix.back() != '/') {
      throw core::InvalidArgument("web server: mount prefix '" + m.url_prefix +
                                  "' must start and end with '/'");
    }
    if (!fs::is_directory(m.directory)) {
      throw std::runtime_error("web server: '" + m.directory + "' (mounted at " + m.url_prefix +
                               ") is not a directory");
    }
  }
  impl_->options = std::move(options);
  impl_->handlers = std::move(handlers);
  beast::error_code ec;
  const auto address = asio::ip::make_address(impl_->options.bind, ec);
  if (ec)
    throw std::runtime_error("web server: bad bind address '" + impl_->options.bind +
                             "': " + ec.message());
  const tcp::endpoint endpoint(address, impl_->options.port);
  auto fail = [&](const char* what) {
    throw std::runtime_error(std::string("web server: cannot ") + what + " " + impl_->options.bind +
                             ":" + std::to_string(impl_->options.port) + ": " + ec.message());
  };
  impl_->acceptor.open(endpoint.protocol(), ec);
  if (ec) fail("open");
  impl_->acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  impl_->acceptor.bind(endpoint, ec);
  if (ec) fail("bind");
  impl_->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) fail("listen on");
  impl_->bound_port = impl_->acceptor.local_endpoint().port();
}

WebServer::~WebServer() { stop(); }

void WebServer::start() {
  if (impl_->thread.joinable() || impl_->stopped) return;
  impl_->accept();
  impl_->thread = std::thread([impl = impl_] { impl->ioc.run(); });
}

void WebServer::stop() noexcept {
  if (impl_->stopped.exchange(true)) return;
  try {
    asio::post(impl_->ioc, [impl = impl_] {
      beast::error_code ignored;
      impl->acceptor.close(ignored);
      std::vector<std::shared_ptr<WsSession>> all;
      {
        std::lock_guard<std::mutex> lock(impl->clients_mutex);
        for (auto& [id, w] : impl->clients) {
          if (auto s = w.lock()) all.push_back(std::move(s));
        }
      }
      for (auto& s : all) s->close(websocket::close_code::going_away);
    });
    if (impl_->thread.joinable()) {
      // Give the close handshakes a moment, then stop whatever is left.
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      impl_->ioc.stop();
      impl_->thread.join();
    }
  } catch (...) {}
  std::lock_guard<std::mutex> lock(impl_->clients_mutex);
  impl_->clients.clear();
}

std::uint16_t WebServer::port() const { return impl_->bound_port; }

std::string WebServer::url() const {
  const std::string host = impl_->options.bind.find(':') != std::string::npos
                               ? "[" + impl_->options.bind + "]"
                               : impl_->options.bind;
  return "http://" + host + ":" + std::to_string(impl_->bound_port) + "/";
}

void WebServer::send_text(ClientId client, std::string text) {
  impl_->post_to(client, Frame{std::make_shared<const std::string>(std::move(text)), false, false});
}

void WebServer::send_binary(ClientId client, Payload frame) {
  impl_->post_to(client, Frame{std::move(frame), true, false});
}

void WebServer::broadcast_text(std::string text, bool droppable) {
  impl_->post_all(Frame{std::make_shared<const std::string>(std::move(text)), false, droppable});
}

void WebServer::broadcast_binary(Payload frame, bool droppable) {
  impl_->post_all(Frame{std::move(frame), true, droppable});
}

std::size_t WebServer::client_count() const {
  std::lock_guard<std::mutex> lock(impl_->clients_mutex);
  return impl_->clients.size();
}

}  // namespace lamina::console
