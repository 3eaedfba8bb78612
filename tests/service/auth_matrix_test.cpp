// Every gRPC method (the progress stream included) and every REST API route, called with each
// kind of bad credentials: each is UNAUTHENTICATED (HTTP 401) and does nothing; the good token
// passes authentication on each. Also: an unauthenticated REST request is answered from its
// headers alone, without its body being read.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "sgalign/v1/sgalign.grpc.pb.h"
#include "tests/service/server_fixture.h"
// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace sgalign::service {
namespace {

constexpr const char* kToken = "matrix-test-token-0123456789";

// One way of presenting credentials: the authorization values sent (none, one or two).
struct Credentials {
  std::string name;
  std::vector<std::string> values;
};

std::vector<Credentials> BadCredentials() {
  const std::string t = kToken;
  return {
      {"no header", {}},
      {"wrong token", {"Bearer not-the-right-token-at-all"}},
      {"wrong scheme", {"Basic " + t}},
      {"scheme only", {"Bearer"}},
      {"no space after the scheme", {"Bearer" + t}},
      {"extra spaces", {"Bearer  " + t}},
      {"token with a suffix", {"Bearer " + t + "x"}},
      {"token with a second word", {"Bearer " + t + " extra"}},
      {"token prefix", {"Bearer " + t.substr(0, t.size() - 1)}},
      {"two headers", {"Bearer " + t, "Bearer " + t}},
  };
}

const Credentials& GoodCredentials() {
  static const Credentials good{"good token", {std::string("Bearer ") + kToken}};
  return good;
}

// Calls one gRPC method with `context`; returns the call's status code.
using GrpcCall = std::function<grpc::StatusCode(v1::SceneAlignment::Stub&, grpc::ClientContext*)>;

std::vector<std::pair<std::string, GrpcCall>> EveryGrpcMethod() {
  std::vector<std::pair<std::string, GrpcCall>> calls;
  const auto unary = [&calls](std::string name, auto method, auto request, auto response) {
    calls.emplace_back(std::move(name), [method, request, response](v1::SceneAlignment::Stub& stub,
                                                                    grpc::ClientContext* context) {
      auto out = response;
      return (stub.*method)(context, request, &out).error_code();
    });
  };
  v1::GetJobRequest get_job;
  get_job.set_job_id("job-00000000000000000000000000000000");
  v1::CancelJobRequest cancel;
  cancel.set_job_id(get_job.job_id());
  v1::WaitJobRequest wait;
  wait.set_job_id(get_job.job_id());
  v1::GetSceneRequest get_scene;
  get_scene.set_scene_ref("sha256:" + std::string(64, '0'));
  unary("UploadScene", &v1::SceneAlignment::Stub::UploadScene, v1::UploadSceneRequest(),
        v1::UploadSceneResponse());
  unary("GetScene", &v1::SceneAlignment::Stub::GetScene, get_scene, v1::GetSceneResponse());
  unary("SubmitJob", &v1::SceneAlignment::Stub::SubmitJob, v1::SubmitJobRequest(), v1::Job());
  unary("GetJob", &v1::SceneAlignment::Stub::GetJob, get_job, v1::Job());
  unary("WaitJob", &v1::SceneAlignment::Stub::WaitJob, wait, v1::Job());
  unary("CancelJob", &v1::SceneAlignment::Stub::CancelJob, cancel, v1::Job());
  unary("ListJobs", &v1::SceneAlignment::Stub::ListJobs, v1::ListJobsRequest(),
        v1::ListJobsResponse());
  unary("Align", &v1::SceneAlignment::Stub::Align, v1::AlignJob(), v1::AlignResult());
  unary("CheckOverlap", &v1::SceneAlignment::Stub::CheckOverlap, v1::OverlapJob(),
        v1::OverlapResult());
  unary("Register", &v1::SceneAlignment::Stub::Register, v1::RegisterJob(),
        v1::RegistrationResult());
  calls.emplace_back("StreamJobProgress",
                     [](v1::SceneAlignment::Stub& stub, grpc::ClientContext* context) {
                       v1::StreamJobProgressRequest request;
                       request.set_job_id("job-00000000000000000000000000000000");
                       auto reader = stub.StreamJobProgress(context, request);
                       v1::Job job;
                       while (reader->Read(&job)) {
                       }
                       return reader->Finish().error_code();
                     });
  return calls;
}

struct RestRoute {
  std::string method;
  std::string path;
};

std::vector<RestRoute> EveryRestRoute() {
  const std::string job = "/v1/jobs/job-00000000000000000000000000000000";
  return {{"POST", "/v1/scenes"},
          {"GET", "/v1/scenes/sha256:" + std::string(64, '0')},
          {"POST", "/v1/jobs"},
          {"GET", "/v1/jobs"},
          {"GET", job},
          {"GET", job + ":wait?timeout=0s"},
          {"POST", job + ":wait?timeout=0s"},
          {"POST", job + ":cancel"},
          {"POST", "/v1/align"},
          {"POST", "/v1/overlap"},
          {"POST", "/v1/register"}};
}

class AuthMatrixTest : public testing::ServerFixture {
 protected:
  void SetUp() override {
    Configure([](AlignmentServerOptions* o, EmbeddedQueueOptions*) {
      o->auth = *TokenAuthenticator::Create("", kToken);
    });
  }

  grpc::StatusCode CallGrpc(const GrpcCall& call, const Credentials& credentials) {
    auto channel = grpc::CreateChannel(GrpcAddress(), grpc::InsecureChannelCredentials());
    auto stub = v1::SceneAlignment::NewStub(channel);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    for (const std::string& value : credentials.values) context.AddMetadata("authorization", value);
    return call(*stub, &context);
  }

  int CallRest(const RestRoute& route, const Credentials& credentials) {
    httplib::Client http("127.0.0.1", RestPort());
    http.set_read_timeout(std::chrono::seconds(20));
    httplib::Headers headers;
    for (const std::string& value : credentials.values) headers.emplace("Authorization", value);
    auto reply = route.method == "GET"
                     ? http.Get(route.path.c_str(), headers)
                     : http.Post(route.path.c_str(), headers, "{}", "application/json");
    return reply ? reply->status : -1;
  }
};

TEST_F(AuthMatrixTest, EveryGrpcMethodRefusesEveryBadCredential) {
  for (const auto& [method, call] : EveryGrpcMethod()) {
    for (const Credentials& bad : BadCredentials()) {
      EXPECT_EQ(CallGrpc(call, bad), grpc::StatusCode::UNAUTHENTICATED)
          << method << " with " << bad.name;
    }
    const grpc::StatusCode good = CallGrpc(call, GoodCredentials());
    EXPECT_NE(good, grpc::StatusCode::UNAUTHENTICATED) << method;
    EXPECT_NE(good, grpc::StatusCode::DEADLINE_EXCEEDED) << method;
  }
  // Nothing was created by any of the refused calls.
  auto jobs = Server().api().ListJobs({});
  ASSERT_TRUE(jobs.ok());
  EXPECT_EQ(jobs->jobs_size(), 0);
}

TEST_F(AuthMatrixTest, EveryRestRouteRefusesEveryBadCredential) {
  for (const RestRoute& route : EveryRestRoute()) {
    for (const Credentials& bad : BadCredentials()) {
      EXPECT_EQ(CallRest(route, bad), 401)
          << route.method << " " << route.path << " with " << bad.name;
    }
    const int good = CallRest(route, GoodCredentials());
    EXPECT_NE(good, 401) << route.method << " " << route.path;
    EXPECT_GT(good, 0) << route.method << " " << route.path;
  }
  auto jobs = Server().api().ListJobs({});
  ASSERT_TRUE(jobs.ok());
  EXPECT_EQ(jobs->jobs_size(), 0);
  // Probes stay open.
  httplib::Client http("127.0.0.1", RestPort());
  EXPECT_EQ(http.Get("/healthz")->status, 200);
  EXPECT_EQ(http.Get("/metrics")->status, 200);
}

// Sends `head` (request line and headers, no body) and returns the first reply line, or "" when
// the server answered nothing within `wait`.
std::string FirstReplyLine(int port, const std::string& head, std::chrono::seconds wait) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval timeout{static_cast<time_t>(wait.count()), 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  std::string data;
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      send(fd, head.data(), head.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(head.size())) {
    char buffer[1024];
    const ssize_t n = recv(fd, buffer, sizeof(buffer), 0);
    if (n > 0) data.assign(buffer, static_cast<std::size_t>(n));
  }
  close(fd);
  return data.substr(0, data.find("\r\n"));
}

TEST_F(AuthMatrixTest, UnauthenticatedRestRequestIsRefusedBeforeItsBodyIsRead) {
  // The body announced is never sent: a server that read it first would answer nothing.
  const std::string head =
      "POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
      "Content-Length: 1000000\r\n\r\n";
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(FirstReplyLine(RestPort(), head, std::chrono::seconds(5)), "HTTP/1.1 401 Unauthorized");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(3));
  // With "Expect: 100-continue" the refusal comes instead of the "100 Continue".
  const std::string expecting =
      "POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer wrong-wrong-wrong-wrong"
      "\r\nExpect: 100-continue\r\nContent-Length: 1000000\r\n\r\n";
  EXPECT_EQ(FirstReplyLine(RestPort(), expecting, std::chrono::seconds(5)),
            "HTTP/1.1 401 Unauthorized");
  // The good token gets "100 Continue".
  const std::string good = "POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer " +
                           std::string(kToken) +
                           "\r\nExpect: 100-continue\r\nContent-Length: 10\r\n\r\n";
  EXPECT_EQ(FirstReplyLine(RestPort(), good, std::chrono::seconds(5)), "HTTP/1.1 100 Continue");
}

}  // namespace
}  // namespace sgalign::service
