// The REST gateway over loopback with hostile bytes: paths, bodies, query parameters and headers
// that are not UTF-8 or not HTTP at all. Each gets a JSON error with the right status, and the
// server stays up and serving (a /healthz and a whole job afterwards).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/service/server_fixture.h"
#include "tests/service/test_scenes.h"

namespace sgalign::service {
namespace {

using client::AlignSpec;
using client::SceneInline;
using testing::MakeScene;

struct RawReply {
  int status = 0;  // 0: no reply
  std::string body;
};

// Sends `request` as raw bytes on a fresh connection and reads the reply until the server closes
// it (every request here asks for "Connection: close" or is not HTTP).
RawReply SendRaw(int port, const std::string& request) {
  RawReply reply;
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return reply;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval timeout{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    close(fd);
    return reply;
  }
  std::size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  std::string data;
  char buffer[4096];
  // Until the server closes, or one whole reply (headers + Content-Length bytes) is in.
  for (;;) {
    const ssize_t n = recv(fd, buffer, sizeof(buffer), 0);
    if (n <= 0) break;
    data.append(buffer, static_cast<std::size_t>(n));
    const std::size_t head = data.find("\r\n\r\n");
    if (head == std::string::npos) continue;
    const std::size_t field = data.find("Content-Length: ");
    if (field == std::string::npos || field > head) continue;
    const std::size_t length = std::stoul(data.substr(field + 16, 20));
    if (data.size() >= head + 4 + length) break;
  }
  close(fd);
  if (data.rfind("HTTP/1.1 ", 0) != 0 || data.size() < 12) return reply;
  reply.status = std::stoi(data.substr(9, 3));
  const std::size_t head_end = data.find("\r\n\r\n");
  if (head_end != std::string::npos) reply.body = data.substr(head_end + 4);
  return reply;
}

std::string Get(const std::string& target, const std::string& extra_headers = "") {
  return "GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + extra_headers +
         "Connection: close\r\n\r\n";
}

std::string Post(const std::string& target, const std::string& body,
                 const std::string& extra_headers = "") {
  return "POST " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + extra_headers +
         "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\nConnection: close\r\n\r\n" + body;
}

class RestRobustnessTest : public testing::ServerFixture {
 protected:
  // The reply has `status` and a JSON error body naming `code` (a gRPC code name).
  void ExpectJsonError(const RawReply& reply, int status, const std::string& code) {
    EXPECT_EQ(reply.status, status) << reply.body;
    const auto body = nlohmann::json::parse(reply.body, nullptr, false);
    ASSERT_FALSE(body.is_discarded()) << "not JSON: " << reply.body;
    EXPECT_EQ(body.value("status", ""), code) << reply.body;
    EXPECT_FALSE(body.value("message", "").empty());
  }

  void ExpectHealthyAndServing() {
    const RawReply health = SendRaw(RestPort(), Get("/healthz"));
    EXPECT_EQ(health.status, 200);
    EXPECT_EQ(health.body, "ok\n");
    auto c = Client();
    auto job = c->Submit(
        AlignSpec(SceneInline(MakeScene("after-src")), SceneInline(MakeScene("after-ref"))));
    ASSERT_TRUE(job.ok()) << job.status().ToString();
    auto done = c->WaitJob(job->job_id(), std::chrono::seconds(30));
    ASSERT_TRUE(done.ok()) << done.status().ToString();
    EXPECT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED);
  }
};

TEST_F(RestRobustnessTest, PercentEncodedInvalidUtf8PathIsNotFoundAndTheServerStaysUp) {
  ExpectJsonError(SendRaw(RestPort(), Get("/%FF")), 404, "NOT_FOUND");
  ExpectJsonError(SendRaw(RestPort(), Get("/%C3%28/%ED%A0%80")), 404, "NOT_FOUND");
  ExpectJsonError(SendRaw(RestPort(), Post("/%FF%FE", "{}")), 404, "NOT_FOUND");
  ExpectHealthyAndServing();
}

TEST_F(RestRobustnessTest, RawInvalidUtf8PathIsAnErrorAndTheServerStaysUp) {
  const RawReply reply = SendRaw(RestPort(), Get("/\xff\xfe\x80"));
  ASSERT_TRUE(reply.status == 404 || reply.status == 400) << reply.status;
  ExpectJsonError(reply, reply.status, reply.status == 404 ? "NOT_FOUND" : "INVALID_ARGUMENT");
  ExpectHealthyAndServing();
}

TEST_F(RestRobustnessTest, InvalidUtf8InRouteParametersIsInvalidArgumentOrNotFound) {
  // A job id, a scene ref and a query parameter echoed in the error message.
  const RawReply job = SendRaw(RestPort(), Get("/v1/jobs/%FF%FF"));
  ASSERT_TRUE(job.status == 400 || job.status == 404) << job.status << " " << job.body;
  ExpectJsonError(job, job.status, job.status == 400 ? "INVALID_ARGUMENT" : "NOT_FOUND");
  ExpectJsonError(SendRaw(RestPort(), Get("/v1/scenes/sha256:%FF")), 400, "INVALID_ARGUMENT");
  ExpectJsonError(SendRaw(RestPort(), Get("/v1/jobs?state=%FF")), 400, "INVALID_ARGUMENT");
  ExpectJsonError(SendRaw(RestPort(), Get("/v1/jobs?kind=%C0%AF")), 400, "INVALID_ARGUMENT");
  ExpectJsonError(SendRaw(RestPort(), Get("/v1/jobs?page_size=%FF")), 400, "INVALID_ARGUMENT");
  ExpectJsonError(SendRaw(RestPort(), Post("/v1/jobs/%FF:cancel", "")), 400, "INVALID_ARGUMENT");
  ExpectHealthyAndServing();
}

TEST_F(RestRobustnessTest, InvalidUtf8BodiesAreInvalidArgument) {
  ExpectJsonError(SendRaw(RestPort(), Post("/v1/jobs", "{\"idempotency_key\": \"\xff\xfe\"}")), 400,
                  "INVALID_ARGUMENT");
  ExpectJsonError(SendRaw(RestPort(), Post("/v1/scenes", "\xff\xff\xff\xff")), 400,
                  "INVALID_ARGUMENT");
  ExpectJsonError(SendRaw(RestPort(), Post("/v1/align", "{\"\xc3\x28\": 1}")), 400,
                  "INVALID_ARGUMENT");
  ExpectJsonError(SendRaw(RestPort(), Post("/v1/jobs?timeout=\xff", "{}")), 400,
                  "INVALID_ARGUMENT");
  ExpectHealthyAndServing();
}

TEST_F(RestRobustnessTest, InvalidUtf8HeadersAreUnauthenticatedWithTokensOn) {
  const std::string token = "a-long-enough-test-token-123";
  Configure([token](AlignmentServerOptions* o, EmbeddedQueueOptions*) {
    o->auth = *TokenAuthenticator::Create("", token);
  });
  ExpectJsonError(SendRaw(RestPort(), Get("/v1/jobs", "Authorization: Bearer \xff\xfe\r\n")), 401,
                  "UNAUTHENTICATED");
  ExpectJsonError(SendRaw(RestPort(), Get("/v1/jobs", "Authorization: \xc3\x28\r\n")), 401,
                  "UNAUTHENTICATED");
  const RawReply other = SendRaw(
      RestPort(), Get("/v1/jobs", "X-Anything: \xff\r\nAuthorization: Bearer " + token + "\r\n"));
  EXPECT_EQ(other.status, 200) << other.body;
  EXPECT_EQ(SendRaw(RestPort(), Get("/healthz")).status, 200);
}

// Found by fuzz_rest_http: httplib applied a Range header to every reply, so `Range: bytes=0-1`
// turned a JSON error into the two bytes `{"`, and two ranges into a multipart body.
TEST_F(RestRobustnessTest, RangeHeadersNeverCutAJsonReply) {
  for (const std::string& range : {std::string("bytes=0-1"), std::string("bytes=5-"),
                                   std::string("bytes=0-0,2-3"), std::string("bytes=100000-")}) {
    const std::string header = "Range: " + range + "\r\n";
    ExpectJsonError(SendRaw(RestPort(), Get("/v1/jobs/job-unknown", header)), 404, "NOT_FOUND");
    ExpectJsonError(SendRaw(RestPort(), Post("/v1/jobs", "{\"spec\": {}}", header)), 400,
                    "INVALID_ARGUMENT");
    ExpectJsonError(SendRaw(RestPort(), Get("/v1/nothing-here", header)), 404, "NOT_FOUND");
    const RawReply listed = SendRaw(RestPort(), Get("/v1/jobs", header));
    EXPECT_EQ(listed.status, 200) << range;
    EXPECT_FALSE(nlohmann::json::parse(listed.body, nullptr, false).is_discarded())
        << range << ": " << listed.body;
  }
  ExpectHealthyAndServing();
}

TEST_F(RestRobustnessTest, RequestsThatAreNotHttpAreAnsweredOrDroppedAndTheServerStaysUp) {
  for (const std::string& junk :
       {std::string("\xff\xfe\xfd\r\n\r\n"), std::string("GET\r\n\r\n"),
        std::string("GET / HTTP/9.9\r\n\r\n"),
        std::string("GET /v1/jobs HTTP/1.1\r\n\xff: x\r\n\r\n"),
        std::string("POST /v1/jobs HTTP/1.1\r\nContent-Length: -5\r\n\r\n"),
        std::string("GET /" + std::string(20000, 'a') + " HTTP/1.1\r\n\r\n")}) {
    const RawReply reply = SendRaw(RestPort(), junk);
    if (reply.status != 0 && reply.status != 200) {
      // Whatever httplib refuses comes back as a JSON error, never as a crash.
      const auto body = nlohmann::json::parse(reply.body, nullptr, false);
      EXPECT_FALSE(body.is_discarded()) << reply.status << ": " << reply.body;
    }
  }
  ExpectHealthyAndServing();
}

}  // namespace
}  // namespace sgalign::service
