// Every gRPC method (the progress stream included) and every REST API route, called with each
// kind of bad credentials: each is UNAUTHENTICATED (HTTP 401) and does nothing; the good token
// passes authentication on each. The column "other tenant's token": every method and route that
// takes a job id or a scene ref, called with a valid token of another tenant on the first
// tenant's job and scenes, is NOT_FOUND (HTTP 404), shows none of their data and changes
// nothing. Also: an unauthenticated REST request is answered from its headers alone, without its
// body being read.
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

#include "service/api/scene_codec.h"
#include "sgalign/v1/sgalign.grpc.pb.h"
#include "tests/service/server_fixture.h"
#include "tests/service/test_scenes.h"
// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace sgalign::service {
namespace {

constexpr const char* kToken = "matrix-test-token-0123456789";        // tenant acme
constexpr const char* kOtherToken = "other-tenant-token-0123456789";  // tenant globex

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
      o->auth = *TokenAuthenticator::Create(
          "", std::string(kToken) + " acme, " + std::string(kOtherToken) + " globex");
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
  auto jobs = Server().api().ListJobs("acme", {});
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
  auto jobs = Server().api().ListJobs("acme", {});
  ASSERT_TRUE(jobs.ok());
  EXPECT_EQ(jobs->jobs_size(), 0);
  // Probes stay open.
  httplib::Client http("127.0.0.1", RestPort());
  EXPECT_EQ(http.Get("/healthz")->status, 200);
  EXPECT_EQ(http.Get("/metrics")->status, 200);
}

// What tenant acme owns: two uploaded scenes and a job on them (with an idempotency key).
struct AcmeObjects {
  std::string scene_a, scene_b, job_id;
};

AcmeObjects CreateAcmeObjects(AlignmentApi& api) {
  AcmeObjects out;
  v1::UploadSceneRequest upload;
  SceneToProto(testing::MakeScene("acme-a"), upload.mutable_scene());
  out.scene_a = api.UploadScene("acme", upload)->scene_ref();
  SceneToProto(testing::MakeScene("acme-b", 5, Eigen::Vector3f(1, 0, 0)), upload.mutable_scene());
  out.scene_b = api.UploadScene("acme", upload)->scene_ref();
  v1::SubmitJobRequest submit;
  submit.mutable_spec()->mutable_align()->mutable_source()->set_scene_ref(out.scene_a);
  submit.mutable_spec()->mutable_align()->mutable_reference()->set_scene_ref(out.scene_b);
  submit.set_idempotency_key("acme-key");
  auto job = api.SubmitJob("acme", submit);
  EXPECT_TRUE(job.ok()) << job.status().ToString();
  out.job_id = job.ok() ? job->job_id() : "";
  return out;
}

// A gRPC call of another tenant on acme's objects: its code and whether its response carried
// anything.
struct ForeignCallResult {
  grpc::StatusCode code;
  bool has_data;
};
using ForeignGrpcCall =
    std::function<ForeignCallResult(v1::SceneAlignment::Stub&, grpc::ClientContext*)>;

// Every gRPC method that takes a job id or a scene ref, on acme's objects.
std::vector<std::pair<std::string, ForeignGrpcCall>> EveryIdTakingGrpcMethod(
    const AcmeObjects& acme) {
  std::vector<std::pair<std::string, ForeignGrpcCall>> calls;
  const auto unary = [&calls](std::string name, auto method, auto request, auto response) {
    calls.emplace_back(std::move(name), [method, request, response](v1::SceneAlignment::Stub& stub,
                                                                    grpc::ClientContext* context) {
      auto out = response;
      const grpc::Status status = (stub.*method)(context, request, &out);
      return ForeignCallResult{status.error_code(), out.ByteSizeLong() > 0};
    });
  };
  v1::GetSceneRequest get_scene;
  get_scene.set_scene_ref(acme.scene_a);
  get_scene.set_include_scene(true);
  v1::GetJobRequest get_job;
  get_job.set_job_id(acme.job_id);
  v1::WaitJobRequest wait;
  wait.set_job_id(acme.job_id);
  wait.mutable_timeout();  // zero: answer at once
  v1::CancelJobRequest cancel;
  cancel.set_job_id(acme.job_id);
  v1::AlignJob align;
  align.mutable_source()->set_scene_ref(acme.scene_a);
  align.mutable_reference()->set_scene_ref(acme.scene_b);
  v1::OverlapJob overlap;
  *overlap.mutable_source() = align.source();
  *overlap.mutable_reference() = align.reference();
  v1::RegisterJob registration;
  *registration.mutable_source() = align.source();
  *registration.mutable_reference() = align.reference();
  v1::SubmitJobRequest submit;
  *submit.mutable_spec()->mutable_align() = align;
  unary("GetScene", &v1::SceneAlignment::Stub::GetScene, get_scene, v1::GetSceneResponse());
  unary("SubmitJob", &v1::SceneAlignment::Stub::SubmitJob, submit, v1::Job());
  unary("GetJob", &v1::SceneAlignment::Stub::GetJob, get_job, v1::Job());
  unary("WaitJob", &v1::SceneAlignment::Stub::WaitJob, wait, v1::Job());
  unary("CancelJob", &v1::SceneAlignment::Stub::CancelJob, cancel, v1::Job());
  unary("Align", &v1::SceneAlignment::Stub::Align, align, v1::AlignResult());
  unary("CheckOverlap", &v1::SceneAlignment::Stub::CheckOverlap, overlap, v1::OverlapResult());
  unary("Register", &v1::SceneAlignment::Stub::Register, registration, v1::RegistrationResult());
  const std::string job_id = acme.job_id;
  calls.emplace_back("StreamJobProgress",
                     [job_id](v1::SceneAlignment::Stub& stub, grpc::ClientContext* context) {
                       v1::StreamJobProgressRequest request;
                       request.set_job_id(job_id);
                       auto reader = stub.StreamJobProgress(context, request);
                       v1::Job job;
                       bool any = false;
                       while (reader->Read(&job)) any = true;
                       return ForeignCallResult{reader->Finish().error_code(), any};
                     });
  return calls;
}

struct RestCall {
  std::string method;
  std::string path;
  std::string body;
};

// Every REST route that takes a job id or a scene ref, on acme's objects.
std::vector<RestCall> EveryIdTakingRestRoute(const AcmeObjects& acme) {
  const std::string job = "/v1/jobs/" + acme.job_id;
  const std::string pair = R"({"source":{"sceneRef":")" + acme.scene_a +
                           R"("},"reference":{"sceneRef":")" + acme.scene_b + R"("}})";
  return {{"GET", "/v1/scenes/" + acme.scene_a + "?include_scene=true", ""},
          {"POST", "/v1/jobs", R"({"spec":{"align":)" + pair + "}}"},
          {"GET", job, ""},
          {"GET", job + ":wait?timeout=0s", ""},
          {"POST", job + ":wait?timeout=0s", "{}"},
          {"POST", job + ":cancel", "{}"},
          {"POST", "/v1/align", pair},
          {"POST", "/v1/overlap", pair},
          {"POST", "/v1/register", pair}};
}

TEST_F(AuthMatrixTest, AnotherTenantsTokenFindsNoJobOrSceneOnAnyGrpcMethod) {
  const AcmeObjects acme = CreateAcmeObjects(Server().api());
  ASSERT_FALSE(acme.job_id.empty());
  const Credentials other{"other tenant's token", {std::string("Bearer ") + kOtherToken}};
  for (const auto& [method, call] : EveryIdTakingGrpcMethod(acme)) {
    auto channel = grpc::CreateChannel(GrpcAddress(), grpc::InsecureChannelCredentials());
    auto stub = v1::SceneAlignment::NewStub(channel);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    context.AddMetadata("authorization", other.values[0]);
    const ForeignCallResult result = call(*stub, &context);
    EXPECT_EQ(result.code, grpc::StatusCode::NOT_FOUND) << method;
    EXPECT_FALSE(result.has_data) << method;
  }
  // The other tenant's calls changed nothing and created nothing; it lists none of acme's jobs.
  v1::GetJobRequest get;
  get.set_job_id(acme.job_id);
  auto job = Server().api().GetJob("acme", get);
  ASSERT_TRUE(job.ok());
  EXPECT_NE(job->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(Server().api().ListJobs("globex", {})->jobs_size(), 0);
  // The owner finds everything with the same calls.
  for (const auto& [method, call] : EveryIdTakingGrpcMethod(acme)) {
    auto channel = grpc::CreateChannel(GrpcAddress(), grpc::InsecureChannelCredentials());
    auto stub = v1::SceneAlignment::NewStub(channel);
    grpc::ClientContext own;
    own.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    own.AddMetadata("authorization", GoodCredentials().values[0]);
    EXPECT_NE(call(*stub, &own).code, grpc::StatusCode::NOT_FOUND) << method << " by the owner";
  }
}

TEST_F(AuthMatrixTest, AnotherTenantsTokenFindsNoJobOrSceneOnAnyRestRoute) {
  const AcmeObjects acme = CreateAcmeObjects(Server().api());
  ASSERT_FALSE(acme.job_id.empty());
  httplib::Client http("127.0.0.1", RestPort());
  http.set_read_timeout(std::chrono::seconds(20));
  const auto call = [&http](const RestCall& route, const char* token) {
    const httplib::Headers headers = {{"Authorization", std::string("Bearer ") + token}};
    return route.method == "GET"
               ? http.Get(route.path.c_str(), headers)
               : http.Post(route.path.c_str(), headers, route.body, "application/json");
  };
  for (const RestCall& route : EveryIdTakingRestRoute(acme)) {
    {
      auto reply = call(route, kOtherToken);
      ASSERT_TRUE(reply) << route.method << " " << route.path;
      EXPECT_EQ(reply->status, 404) << route.method << " " << route.path << ": " << reply->body;
      EXPECT_NE(reply->body.find("NOT_FOUND"), std::string::npos) << reply->body;
      for (const char* data : {"\"state\"", "\"objects\"", "acme", "JOB_STATE"}) {
        EXPECT_EQ(reply->body.find(data), std::string::npos)
            << route.method << " " << route.path << " shows " << data << ": " << reply->body;
      }
    }
  }
  auto jobs = http.Get("/v1/jobs", {{"Authorization", std::string("Bearer ") + kOtherToken}});
  ASSERT_TRUE(jobs);
  EXPECT_EQ(jobs->status, 200);
  EXPECT_EQ(jobs->body.find(acme.job_id), std::string::npos) << jobs->body;
  v1::GetJobRequest get;
  get.set_job_id(acme.job_id);
  EXPECT_NE(Server().api().GetJob("acme", get)->state(), v1::JOB_STATE_CANCELLED);
  EXPECT_EQ(Server().api().ListJobs("globex", {})->jobs_size(), 0);
  for (const RestCall& route : EveryIdTakingRestRoute(acme)) {
    auto reply = call(route, kToken);
    ASSERT_TRUE(reply);
    EXPECT_NE(reply->status, 404) << route.method << " " << route.path << " by the owner";
  }
}

TEST_F(AuthMatrixTest, AnIdempotencyKeyOfAnotherTenantNamesNoJobOfIt) {
  const AcmeObjects acme = CreateAcmeObjects(Server().api());
  // globex sends acme's key with a request of its own: a new job of globex's, not acme's job
  // and not a conflict that would reveal the key is in use.
  v1::UploadSceneRequest upload;
  SceneToProto(testing::MakeScene("globex-a"), upload.mutable_scene());
  const std::string ref = Server().api().UploadScene("globex", upload)->scene_ref();
  v1::SubmitJobRequest submit;
  submit.mutable_spec()->mutable_align()->mutable_source()->set_scene_ref(ref);
  submit.mutable_spec()->mutable_align()->mutable_reference()->set_scene_ref(ref);
  submit.set_idempotency_key("acme-key");
  auto job = Server().api().SubmitJob("globex", submit);
  ASSERT_TRUE(job.ok()) << job.status().ToString();
  EXPECT_NE(job->job_id(), acme.job_id);
  auto again = Server().api().SubmitJob("globex", submit);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->job_id(), job->job_id());
  EXPECT_EQ(Server().api().ListJobs("acme", {})->jobs_size(), 1);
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
