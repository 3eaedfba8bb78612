// Raw bytes at the REST gateway (service/rest/rest_gateway.h) of an in-process server: an
// AlignmentServer over the embedded backend, bearer tokens on (two tenants), two worker slots
// running the label-matching test pipeline, so that jobs and synchronous calls finish. The
// server starts once, on free loopback ports, and lives as long as the process.
//
// Why a loopback connection per input: the gateway is cpp-httplib's server, which parses
// requests itself and takes bytes from its accept loop only; its connection queue, the
// authentication before the body is read and the error handlers all sit behind that loop. A
// real connection exercises exactly what a client reaches, without changing the gateway for
// the fuzzer. Each input is one connection: its bytes are sent, the sending side is shut down
// (httplib then sees the end of the stream instead of waiting for another keep-alive request),
// and the replies are read until the server closes. The next input starts only after that, so
// the handling of one input never overlaps the next. What stays nondeterministic is the worker
// threads' work on jobs that earlier inputs submitted; libFuzzer tolerates it (at worst it keeps
// an input for coverage that another input's job produced).
//
// Findings beyond crashes: no answer and no close within 30 s (a hang), a connection refused (the
// server died), a reply that is not HTTP, and a JSON reply that is not valid JSON.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "fuzz/fuzz_check.h"
#include "service/server/alignment_server.h"
#include "tests/service/label_matching_pipeline.h"

namespace {

using namespace sgalign::service;
using sgalign::fuzz::Check;

// The tokens of fuzz/make_seeds.cpp's requests.
constexpr const char* kTokens = "fuzz-token-of-tenant-a tenant-a,fuzz-token-of-tenant-b tenant-b";

int g_rest_port = 0;

// Starts the server; everything it uses is deliberately never destroyed (its threads run until
// the process exits).
void StartServer() {
  spdlog::set_level(spdlog::level::off);
  EmbeddedQueueOptions queue;
  queue.max_depth = 1000;
  EmbeddedStoreOptions stores;
  stores.result_ttl = std::chrono::seconds(2);  // finished jobs do not pile up over a campaign
  stores.scene_ttl = std::chrono::seconds(60);
  stores.max_scene_bytes = std::int64_t{64} << 20;
  auto* backend = new ServiceBackend(NewEmbeddedBackend(queue, stores));
  auto* pipeline = new testing::LabelMatchingPipeline();
  AlignmentServerOptions options;
  options.grpc = {"127.0.0.1", 0};
  options.rest = ListenAddress{"127.0.0.1", 0};
  options.worker_slots = 2;
  options.worker.worker_id = "fuzz-worker";
  options.worker.dequeue_wait = std::chrono::milliseconds(20);
  options.worker.monitor_interval = std::chrono::milliseconds(10);
  options.worker.retry_backoff = std::chrono::milliseconds(1);
  options.api.watch_poll_interval = std::chrono::milliseconds(5);
  options.api.limits.max_wait = std::chrono::seconds(5);
  options.api.limits.default_sync_timeout = std::chrono::seconds(10);
  options.rest_threads = 8;
  auto auth = TokenAuthenticator::Create("", kTokens);
  Check(auth.ok(), "the fuzz tokens are accepted");
  options.auth = *auth;
  auto* server = new AlignmentServer(*backend, pipeline, std::move(options));
  const sgalign::Status started = server->Start();
  if (!started.ok()) {
    std::fprintf(stderr, "cannot start the server: %s\n", started.ToString().c_str());
    std::exit(1);
  }
  g_rest_port = server->rest_port();
}

// connect() that survives signals: libFuzzer's timer (SIGALRM, every second) interrupts it, and
// an interrupted connect goes on in the background; poll() then waits for its outcome.
bool Connect(int fd, const sockaddr_in& addr) {
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0) return true;
  if (errno != EINTR) return false;
  pollfd p{fd, POLLOUT, 0};
  int ready = 0;
  do {
    ready = ::poll(&p, 1, 30'000);
  } while (ready < 0 && errno == EINTR);
  if (ready <= 0) return false;
  int error = 0;
  socklen_t length = sizeof(error);
  if (::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length) != 0) return false;
  errno = error;
  return error == 0;
}

// One connection: sends `request`, half-closes, returns everything the server sent.
std::string Exchange(std::string_view request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  Check(fd >= 0, "a socket is available");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(g_rest_port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval timeout{30, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof(timeout));
  // This side closes first (the half-close below), so each connection leaves a TIME_WAIT entry
  // for 60 s: at hundreds of inputs a second one source address runs out of ephemeral ports. The
  // connections therefore come from 127.1.x.y in turn (all of 127/8 is loopback), each address
  // reused only after 64,000 connections.
  static std::uint32_t next_source = 0;
  sockaddr_in source{};
  source.sin_family = AF_INET;
  source.sin_addr.s_addr = htonl((127U << 24) | (1U << 16) | (1U + next_source++ % 64000U));
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&source), sizeof(source)) != 0) {
    std::perror("bind");
    Check(false, "the client socket binds to a loopback address");
  }
  if (!Connect(fd, addr)) {
    std::perror("connect");
    Check(false, "the REST gateway accepts a connection");
  }
  std::size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = ::send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the server may answer and close before it has read everything
    sent += static_cast<std::size_t>(n);
  }
  ::shutdown(fd, SHUT_WR);
  std::string reply;
  char buffer[16384];
  for (;;) {
    const ssize_t n = ::recv(fd, buffer, sizeof(buffer), 0);
    if (n > 0) {
      reply.append(buffer, static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    Check(!(n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)),
          "the REST gateway answers and closes the connection within 30 s");
    break;  // closed (or reset after its answer)
  }
  ::close(fd);
  return reply;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// The value of header `name` (lower case) in a response head, or "" when absent.
std::string HeaderValue(std::string_view head, std::string_view name) {
  const std::string lower = Lower(head);
  const std::string key = "\r\n" + std::string(name) + ":";
  const std::size_t at = lower.find(key);
  if (at == std::string::npos) return "";
  std::size_t begin = at + key.size();
  while (begin < head.size() && head[begin] == ' ') ++begin;
  const std::size_t end = head.find("\r\n", begin);
  return std::string(head.substr(begin, end == std::string_view::npos ? end : end - begin));
}

// Walks the responses of one connection (pipelined requests get one each): every response
// starts with a status line, and a JSON body is valid JSON (invalid UTF-8 in requests is
// replaced, never echoed). Stops at a response it cannot delimit.
void CheckReplies(std::string_view reply) {
  std::size_t pos = 0;
  while (pos < reply.size()) {
    const std::size_t head_end = reply.find("\r\n\r\n", pos);
    if (head_end == std::string_view::npos) return;
    const std::string_view head = reply.substr(pos, head_end - pos);
    Check(head.rfind("HTTP/1.1 ", 0) == 0, "every reply starts with an HTTP/1.1 status line");
    pos = head_end + 4;
    if (head.rfind("HTTP/1.1 100 ", 0) == 0) continue;  // interim: no body
    const std::string length_text = HeaderValue(head, "content-length");
    if (length_text.empty()) return;
    const std::size_t length = std::strtoull(length_text.c_str(), nullptr, 10);
    if (reply.size() - pos < length) return;
    const std::string_view body = reply.substr(pos, length);
    if (Lower(HeaderValue(head, "content-type")).rfind("application/json", 0) == 0 &&
        !nlohmann::json::accept(body)) {
      std::fprintf(stderr, "reply:\n%.*s\n%.*s\n", static_cast<int>(head.size()), head.data(),
                   static_cast<int>(std::min<std::size_t>(body.size(), 4096)), body.data());
      Check(false, "a JSON reply is valid JSON");
    }
    pos += length;
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  StartServer();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string reply = Exchange(std::string_view(reinterpret_cast<const char*>(data), size));
  CheckReplies(reply);
  return 0;
}
