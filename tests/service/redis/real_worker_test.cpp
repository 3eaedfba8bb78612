// The real `sgalign-worker` binary (the SGAligner pipeline, here with a random-init model) over
// a real redis-server, the front end in this process: it runs a submitted align job, says in its
// log which model it serves, and drains on SIGTERM.
#include <signal.h>

#include <gtest/gtest.h>

#include "sgalign/v1/sgalign.pb.h"
#include "tests/service/redis/redis_service_harness.h"

namespace sgalign::testing {
namespace {

// AlignRequest() with 64 points per object (the pipeline drops objects of fewer than 50): a
// small box of points around each object's first point.
v1::SubmitJobRequest DenseAlignRequest(const std::vector<std::string>& source_labels) {
  v1::SubmitJobRequest request = AlignRequest(source_labels);
  v1::AlignJob* align = request.mutable_spec()->mutable_align();
  for (v1::SceneGraph* scene :
       {align->mutable_source()->mutable_scene(), align->mutable_reference()->mutable_scene()}) {
    for (v1::SceneObject& object : *scene->mutable_objects()) {
      auto* xyz = object.mutable_points()->mutable_xyz();
      const float x = xyz->Get(0), y = xyz->Get(1), z = xyz->Get(2);
      xyz->Clear();
      object.mutable_points()->clear_rgb();
      for (int i = 0; i < 64; ++i) {
        xyz->Add(x + 0.05F * static_cast<float>(i % 4));
        xyz->Add(y + 0.05F * static_cast<float>((i / 4) % 4));
        xyz->Add(z + 0.05F * static_cast<float>(i / 16) + 0.01F * static_cast<float>(object.id()));
      }
    }
  }
  return request;
}

class RealWorkerTest : public RedisServiceTest {
 protected:
  ChildProcess StartRealWorker(const std::string& worker_id, std::vector<std::string> extra) {
    std::vector<std::string> argv = {
        SGALIGN_WORKER_BINARY, "--redis", server_->url(),     "--worker-id", worker_id,
        "--concurrency",       "1",       "--metrics-listen", "off"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto child = ChildProcess::Spawn(argv, logs_->path() / (worker_id + ".log"));
    EXPECT_TRUE(child.ok()) << child.status().ToString();
    return child.ok() ? std::move(child).value() : ChildProcess();
  }
};

TEST_F(RealWorkerTest, AlignJobIsRunByTheSgalignWorkerWithTheRealPipeline) {
  ChildProcess worker = StartRealWorker("real-1", {"--model", "random-init"});
  const std::string id = Submit(DenseAlignRequest({"chair", "table", "lamp", "sofa"}));
  const service::JobRecord done = WaitUntilTerminal(id);
  ASSERT_EQ(done.state, service::JobState::kSucceeded) << done.error.ToString() << "\n"
                                                       << WorkerLog("real-1");
  v1::JobResult result;
  ASSERT_TRUE(result.ParseFromString(done.result));
  ASSERT_TRUE(result.has_align());
  EXPECT_EQ(result.align().matches_size(), 4);
  for (const v1::NodeMatch& m : result.align().matches()) {
    EXPECT_GE(m.src_id(), 1);
    EXPECT_LE(m.src_id(), 4);
    ASSERT_GT(m.candidates_size(), 0);
    EXPECT_GE(m.candidates(0).ref_id(), 1);
    EXPECT_LE(m.candidates(0).ref_id(), 3);
  }
  EXPECT_EQ(worker.Stop(SIGTERM), 0);
  EXPECT_NE(WorkerLog("real-1").find("RANDOM-INIT"), std::string::npos) << WorkerLog("real-1");
}

TEST_F(RealWorkerTest, AModelFileThatDoesNotExistStopsTheWorkerWithAReason) {
  ChildProcess worker =
      StartRealWorker("real-2", {"--model", "/nonexistent/sgaligner.safetensors"});
  EXPECT_NE(worker.Wait(std::chrono::seconds(60)), 0);
  EXPECT_NE(WorkerLog("real-2").find("/nonexistent/sgaligner.safetensors"), std::string::npos)
      << WorkerLog("real-2");
}

}  // namespace
}  // namespace sgalign::testing
