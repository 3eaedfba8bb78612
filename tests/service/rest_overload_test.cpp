// The REST gateway under a connection burst: many more simultaneous connections than it has
// threads, against a small queue depth. Every request gets an HTTP answer with a JSON body:
// 200 (accepted) or 429/503 (RESOURCE_EXHAUSTED / UNAVAILABLE); none is closed unanswered.
#include <chrono>
#include <latch>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/service/server_fixture.h"
#include "tests/service/test_scenes.h"
// Last: httplib pulls in <resolv.h>, whose `_res` macro breaks Eigen headers included after it.
#include <httplib.h>

namespace sgalign::service {
namespace {

using client::AlignSpec;
using client::SceneInline;
using testing::MakeScene;

struct BurstReply {
  int status = 0;  // 0: no HTTP answer
  std::string error;
  bool json = false;
};

// Releases `requests` simultaneous POST /v1/jobs, each on its own connection.
std::vector<BurstReply> SubmitBurst(int port, int requests) {
  v1::SubmitJobRequest submit;
  *submit.mutable_spec() =
      AlignSpec(SceneInline(MakeScene("burst-src")), SceneInline(MakeScene("burst-ref")));
  std::string body;
  EXPECT_TRUE(google::protobuf::util::MessageToJsonString(submit, &body).ok());
  std::vector<BurstReply> replies(static_cast<std::size_t>(requests));
  std::latch go(requests + 1);
  std::vector<std::thread> threads;
  threads.reserve(replies.size());
  for (int i = 0; i < requests; ++i) {
    threads.emplace_back([&, i] {
      httplib::Client http("127.0.0.1", port);
      http.set_connection_timeout(std::chrono::seconds(60));
      http.set_read_timeout(std::chrono::seconds(60));
      go.arrive_and_wait();
      auto reply = http.Post("/v1/jobs", body, "application/json");
      BurstReply& out = replies[static_cast<std::size_t>(i)];
      if (!reply) {
        out.error = httplib::to_string(reply.error());
        return;
      }
      out.status = reply->status;
      out.json = nlohmann::json::accept(reply->body);
    });
  }
  go.arrive_and_wait();
  for (std::thread& t : threads) t.join();
  return replies;
}

// Counts the answers by HTTP status ("none (<error>)" without one) and checks each is 200, 429
// or 503 with a JSON body.
std::map<std::string, int> CheckEveryAnswer(const std::vector<BurstReply>& replies) {
  std::map<std::string, int> answers;
  for (const BurstReply& reply : replies) {
    answers[reply.status == 0 ? "none (" + reply.error + ")" : std::to_string(reply.status)]++;
    const bool expected = reply.status == 200 || reply.status == 429 || reply.status == 503;
    EXPECT_TRUE(expected && reply.json) << "HTTP " << reply.status << " " << reply.error;
  }
  return answers;
}

std::string Summary(const std::map<std::string, int>& answers) {
  std::string summary;
  for (const auto& [what, count] : answers) summary += what + ": " + std::to_string(count) + " ";
  return summary;
}

class RestOverloadTest : public testing::ServerFixture {
 protected:
  void ExpectStillServing() {
    httplib::Client http("127.0.0.1", RestPort());
    auto health = http.Get("/healthz");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200);
  }
};

// Before the listen backlog was widened, about a third of such a burst had its connection reset
// before any reply.
TEST_F(RestOverloadTest, EveryRequestOfABurstGetsAJsonAnswerOkOrOverloaded) {
  Configure([](AlignmentServerOptions* options, EmbeddedQueueOptions* queue) {
    options->rest_threads = 4;
    queue->max_depth = 10;
  });
  Server();
  const std::map<std::string, int> answers = CheckEveryAnswer(SubmitBurst(RestPort(), 300));
  EXPECT_GT(answers.count("200"), 0U) << Summary(answers);
  ExpectStillServing();
}

TEST_F(RestOverloadTest, ConnectionsPastTheQueueLimitAreAnswered503AtOnce) {
  Configure([](AlignmentServerOptions* options, EmbeddedQueueOptions* queue) {
    options->rest_threads = 4;
    options->rest_max_queued_connections = 8;
    queue->max_depth = 10;
  });
  Server();
  const std::map<std::string, int> answers = CheckEveryAnswer(SubmitBurst(RestPort(), 300));
  EXPECT_GT(answers.count("200"), 0U) << Summary(answers);
  EXPECT_GT(answers.count("503"), 0U) << Summary(answers);
  ExpectStillServing();
}

}  // namespace
}  // namespace sgalign::service
