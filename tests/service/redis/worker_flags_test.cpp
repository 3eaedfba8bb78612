// sgalign-worker's flags: the object encoder's precision reaches the pipeline config; a bad
// name is a clear error. (The other flags are exercised by the Redis end-to-end tests.)
#include "worker/worker_flags.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sgalign::worker {
namespace {

StatusOr<WorkerSettings> Parse(std::vector<std::string> argv) {
  CLI::App app;
  WorkerFlags flags;
  AddWorkerFlags(app, &flags);
  std::vector<const char*> args = {"sgalign-worker", "--redis", "redis://127.0.0.1:6379"};
  for (const std::string& a : argv) args.push_back(a.c_str());
  app.parse(static_cast<int>(args.size()), args.data());
  return WorkerSettingsFromFlags(flags);
}

TEST(WorkerFlags, PrecisionIsFp32UnlessBf16IsAsked) {
  const auto plain = Parse({});
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  EXPECT_EQ(plain->pipeline.precision, model::kernels::Precision::kFp32);
  const auto bf16 = Parse({"--precision", "bf16"});
  ASSERT_TRUE(bf16.ok()) << bf16.status().ToString();
  EXPECT_EQ(bf16->pipeline.precision, model::kernels::Precision::kBf16);
  const auto bad = Parse({"--precision", "int8"});
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("--precision"), std::string::npos)
      << bad.status().ToString();
}

}  // namespace
}  // namespace sgalign::worker
