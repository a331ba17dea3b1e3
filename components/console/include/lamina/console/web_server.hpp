// The console's HTTP + WebSocket server (Boost.Beast over Boost.Asio, one I/O thread): serves
// the page's static files from a few mounted folders and speaks WebSocket on /ws. It knows
// nothing of DDS: the glue hands it text (JSON) and binary frames and gets the browsers'
// messages back through Handlers, which run on the server's I/O thread.
//
// Safety of the surface it exposes: it binds where it is told (127.0.0.1 by default), serves
// only files under its mounts (no "..", no hidden files, no symlink escapes), caps request and
// message sizes, and closes a client that is too slow to drain its queue.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace lamina::console {

struct Mount {
  std::string url_prefix;  // "/" or "/vendor/three/": must start and end with '/'
  std::string directory;   // served below that prefix
};

struct WebServerOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 0;  // 0: the kernel picks a free one (see WebServer::port())
  std::vector<Mount> mounts;
  std::string websocket_path = "/ws";
  std::size_t max_message_bytes = 1 << 20;    // a browser message larger than this closes it
  std::size_t max_queued_bytes = 256u << 20;  // per client; then droppable frames are dropped
  std::size_t max_droppable_queued = 8;       // droppable frames kept waiting per client
};

class WebServer {
 public:
  using ClientId = std::uint64_t;
  struct Handlers {
    std::function<void(ClientId)> on_open;
    std::function<void(ClientId, const std::string& text)> on_text;
    std::function<void(ClientId)> on_close;
  };
  // A frame shared between clients without a copy.
  using Payload = std::shared_ptr<const std::string>;

  // Binds and listens (std::runtime_error naming the address and the reason on failure, or on
  // a mount that is not a directory); serving starts with start().
  WebServer(WebServerOptions options, Handlers handlers);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  void start();
  void stop() noexcept;  // idempotent: closes every client, joins the I/O thread

  std::uint16_t port() const;
  std::string url() const;  // "http://ADDRESS:PORT/"

  // Thread-safe; queued on the I/O thread. Droppable frames (telemetry) are the first to go
  // when a client falls behind; the others are kept until max_queued_bytes.
  void send_text(ClientId client, std::string text);
  void send_binary(ClientId client, Payload frame);
  void broadcast_text(std::string text, bool droppable = false);
  void broadcast_binary(Payload frame, bool droppable = false);
  std::size_t client_count() const;

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

// Content type for a file name by extension ("application/octet-stream" otherwise).
std::string content_type_for(const std::string& path);
// The file a URL target maps to under the mounts, or "" when it is outside them, hidden, or
// not a regular file. "/" is "/index.html". The query string is ignored.
std::string resolve_target(const std::vector<Mount>& mounts, const std::string& target);

}  // namespace lamina::console
