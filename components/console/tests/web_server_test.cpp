// The console's web server alone, over real sockets on 127.0.0.1 (ephemeral ports): static
// files and what it refuses, WebSocket text both ways, binary broadcast to several clients,
// malformed requests and oversized messages.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <unistd.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "lamina/core/errors.hpp"
#include "lamina/console/web_server.hpp"

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace lamina::console {
namespace {

class WebServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("lamina_console_ws_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(root_ / "app");
    fs::create_directories(root_ / "three" / "build");
    fs::create_directories(root_ / "secret");
    std::ofstream(root_ / "app" / "index.html") << "<html>console</html>";
    std::ofstream(root_ / "app" / "console.js") << "export const x = 1;";
    std::ofstream(root_ / "app" / ".hidden") << "no";
    std::ofstream(root_ / "three" / "build" / "three.module.js") << "export const THREE = 1;";
    std::ofstream(root_ / "secret" / "key.txt") << "secret";
    fs::create_symlink(root_ / "secret" / "key.txt", root_ / "app" / "escape.txt");
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(root_);
  }

  void start(WebServer::Handlers h = {}, std::size_t max_message = 1 << 20) {
    WebServerOptions o;
    o.mounts = {{"/", (root_ / "app").string()}, {"/vendor/three/", (root_ / "three").string()}};
    o.max_message_bytes = max_message;
    server_ = std::make_unique<WebServer>(o, std::move(h));
    server_->start();
  }

  http::response<http::string_body> get(const std::string& target,
                                        http::verb verb = http::verb::get) {
    asio::io_context ioc;
    beast::tcp_stream s(ioc);
    s.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
    http::request<http::empty_body> req(verb, target, 11);
    req.set(http::field::host, "127.0.0.1");
    http::write(s, req);
    beast::flat_buffer b;
    http::response_parser<http::string_body> parser;
    parser.skip(verb == http::verb::head);  // a HEAD response has a length but no body
    http::read(s, b, parser);
    return parser.release();
  }

  std::unique_ptr<websocket::stream<tcp::socket>> connect_ws(asio::io_context& ioc,
                                                             const std::string& path = "/ws") {
    auto ws = std::make_unique<websocket::stream<tcp::socket>>(ioc);
    ws->next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
    ws->handshake("127.0.0.1", path);
    return ws;
  }

  fs::path root_;
  std::unique_ptr<WebServer> server_;
};

TEST_F(WebServerTest, BindsLoopbackOnAFreePortAndServesMountedFiles) {
  start();
  ASSERT_NE(server_->port(), 0);
  EXPECT_EQ(server_->url(), "http://127.0.0.1:" + std::to_string(server_->port()) + "/");
  auto index = get("/");
  EXPECT_EQ(index.result(), http::status::ok);
  EXPECT_EQ(index.body(), "<html>console</html>");
  EXPECT_EQ(index[http::field::content_type], "text/html; charset=utf-8");
  auto js = get("/console.js?v=2");
  EXPECT_EQ(js.result(), http::status::ok);
  EXPECT_EQ(js[http::field::content_type], "text/javascript; charset=utf-8");
  auto three = get("/vendor/three/build/three.module.js");
  EXPECT_EQ(three.result(), http::status::ok);
  EXPECT_EQ(three.body(), "export const THREE = 1;");
  auto head = get("/console.js", http::verb::head);
  EXPECT_EQ(head.result(), http::status::ok);
  EXPECT_EQ(head[http::field::content_length], "19");
  EXPECT_TRUE(head.body().empty());
}

TEST_F(WebServerTest, RefusesWhatIsOutsideTheMounts) {
  start();
  for (const std::string t :
       {"/../secret/key.txt", "/vendor/three/../../secret/key.txt", "/.hidden", "/escape.txt",
        "/missing.js", "/vendor/three/build", "/%2e%2e/secret/key.txt"}) {
    auto r = get(t);
    EXPECT_EQ(r.result(), http::status::not_found) << t;
    EXPECT_EQ(r.body().find("secret\n"), std::string::npos) << t;
    EXPECT_NE(r.body(), "secret") << t;
  }
  EXPECT_EQ(get("/", http::verb::post).result(), http::status::method_not_allowed);
}

TEST_F(WebServerTest, AnswersAMalformedRequestWith400AndKeepsServing) {
  start();
  asio::io_context ioc;
  tcp::socket s(ioc);
  s.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
  const std::string garbage = "NOT A REQUEST\x01\x02\r\n\r\n";
  asio::write(s, asio::buffer(garbage));
  std::string reply;
  beast::error_code ec;
  char buf[512];
  for (;;) {
    const auto n = s.read_some(asio::buffer(buf), ec);
    reply.append(buf, n);
    if (ec) break;
  }
  EXPECT_NE(reply.find("400 Bad Request"), std::string::npos) << reply;
  EXPECT_EQ(get("/").result(), http::status::ok);  // the server is still there
}

TEST_F(WebServerTest, WebSocketTextBothWaysAndBinaryBroadcast) {
  std::mutex m;
  std::condition_variable cv;
  std::vector<WebServer::ClientId> opened;
  std::vector<std::pair<WebServer::ClientId, std::string>> received;
  int closed = 0;
  WebServer::Handlers h;
  h.on_open = [&](WebServer::ClientId id) {
    std::lock_guard<std::mutex> l(m);
    opened.push_back(id);
    cv.notify_all();
  };
  h.on_text = [&](WebServer::ClientId id, const std::string& t) {
    {
      std::lock_guard<std::mutex> l(m);
      received.emplace_back(id, t);
      cv.notify_all();
    }
    server_->send_text(id, "echo:" + t);
  };
  h.on_close = [&](WebServer::ClientId) {
    std::lock_guard<std::mutex> l(m);
    ++closed;
    cv.notify_all();
  };
  start(h);
  asio::io_context ioc;
  auto a = connect_ws(ioc);
  auto b = connect_ws(ioc);
  {
    std::unique_lock<std::mutex> l(m);
    ASSERT_TRUE(cv.wait_for(l, 5s, [&] { return opened.size() == 2; }));
  }
  EXPECT_EQ(server_->client_count(), 2u);
  a->write(asio::buffer(std::string(R"({"type":"stop"})")));
  beast::flat_buffer buf;
  a->read(buf);
  EXPECT_TRUE(a->got_text());
  EXPECT_EQ(beast::buffers_to_string(buf.data()), R"(echo:{"type":"stop"})");
  buf.consume(buf.size());

  std::string big(3 << 20, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 7);
  server_->broadcast_binary(std::make_shared<const std::string>(big));
  for (auto* ws : {a.get(), b.get()}) {
    ws->read(buf);
    EXPECT_FALSE(ws->got_text());
    EXPECT_EQ(beast::buffers_to_string(buf.data()), big);
    buf.consume(buf.size());
  }
  a->close(websocket::close_code::normal);
  {
    std::unique_lock<std::mutex> l(m);
    EXPECT_TRUE(cv.wait_for(l, 5s, [&] { return closed == 1; }));
    EXPECT_EQ(received.size(), 1u);
  }
  server_->stop();  // no handler runs after stop(): the locals they use may go now
}

TEST_F(WebServerTest, OversizedMessageClosesOnlyThatClient) {
  std::mutex m;
  std::condition_variable cv;
  int opened = 0, closed = 0;
  WebServer::Handlers h;
  h.on_open = [&](WebServer::ClientId) {
    std::lock_guard<std::mutex> l(m);
    ++opened;
    cv.notify_all();
  };
  h.on_close = [&](WebServer::ClientId) {
    std::lock_guard<std::mutex> l(m);
    ++closed;
    cv.notify_all();
  };
  start(h, 1024);
  asio::io_context ioc;
  auto bad = connect_ws(ioc);
  auto good = connect_ws(ioc);
  {
    std::unique_lock<std::mutex> l(m);
    ASSERT_TRUE(cv.wait_for(l, 5s, [&] { return opened == 2; }));
  }
  beast::error_code ec;
  bad->write(asio::buffer(std::string(4096, 'x')), ec);
  beast::flat_buffer buf;
  bad->read(buf, ec);
  EXPECT_TRUE(ec) << "the oversized message's client must be closed";
  {
    std::unique_lock<std::mutex> l(m);
    EXPECT_TRUE(cv.wait_for(l, 5s, [&] { return closed == 1; }));
  }
  server_->broadcast_text("still here");
  good->read(buf);
  EXPECT_EQ(beast::buffers_to_string(buf.data()), "still here");
  server_->stop();
}

TEST_F(WebServerTest, RefusesAWebSocketFromAnotherOrigin) {
  start();
  asio::io_context ioc;
  const std::string self = "127.0.0.1:" + std::to_string(server_->port());
  auto with_origin = [&](const std::string& origin) {
    websocket::stream<tcp::socket> ws(ioc);
    ws.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), server_->port()));
    ws.set_option(websocket::stream_base::decorator(
        [origin](websocket::request_type& req) { req.set(http::field::origin, origin); }));
    beast::error_code ec;
    ws.handshake(self, "/ws", ec);
    return !ec;
  };
  EXPECT_FALSE(with_origin("http://evil.example"));
  EXPECT_FALSE(with_origin("http://127.0.0.1:1"));
  EXPECT_TRUE(with_origin("http://" + self));  // the console's own page
}

TEST_F(WebServerTest, UpgradeOnlyOnTheWebSocketPath) {
  start();
  asio::io_context ioc;
  EXPECT_THROW(connect_ws(ioc, "/other"), beast::system_error);
}

TEST_F(WebServerTest, BadOptionsAreClearErrors) {
  WebServerOptions o;
  o.mounts = {{"/", (root_ / "nope").string()}};
  EXPECT_THROW(WebServer(o, {}), std::runtime_error);
  o.mounts = {{"vendor", (root_ / "app").string()}};
  EXPECT_THROW(WebServer(o, {}), lamina::core::InvalidArgument);
  o.mounts.clear();
  o.bind = "not-an-address";
  EXPECT_THROW(WebServer(o, {}), std::runtime_error);
  // A port in use: bind the same port twice.
  WebServerOptions first;
  WebServer a(first, {});
  WebServerOptions second;
  second.port = a.port();
  try {
    WebServer b(second, {});
    FAIL() << "second bind on port " << a.port() << " succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(a.port())), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lamina::console
