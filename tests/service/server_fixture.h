// Starts the whole service in-process (AlignmentServer over the embedded backend, with the
// label-matching test pipeline) on free loopback ports, for the end-to-end tests.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "client/lib/alignment_client.h"
#include "service/server/alignment_server.h"
#include "tests/service/label_matching_pipeline.h"

namespace sgalign::service::testing {

// Makes the backend ServerFixture::Server() runs on, from the queue options a test configured.
// Unset: the embedded backend. tests/service/redis/ installs one that runs this same suite over
// a real Redis.
using ServerBackendFactory = std::function<ServiceBackend(const EmbeddedQueueOptions&)>;
void SetServerBackendFactory(ServerBackendFactory factory);
// The backend the installed factory makes (the embedded one when none is installed), for suites
// that build their own server (localize_e2e_test.cpp, with the real pipeline).
ServiceBackend MakeServerBackend(const EmbeddedQueueOptions& queue);

class ServerFixture : public ::testing::Test {
 protected:
  // Adjusts the server's options before Start(); call in a test before Server().
  void Configure(std::function<void(AlignmentServerOptions*, EmbeddedQueueOptions*)> change);
  // Starts the server on first use.
  AlignmentServer& Server();
  // A client of the server's gRPC port (token may be empty).
  std::unique_ptr<client::AlignmentClient> Client(const std::string& token = "");
  std::string GrpcAddress();
  int RestPort();

  void TearDown() override;

  LabelMatchingPipeline pipeline_;

 private:
  std::function<void(AlignmentServerOptions*, EmbeddedQueueOptions*)> change_;
  std::unique_ptr<ServiceBackend> backend_;
  std::unique_ptr<AlignmentServer> server_;
};

// Raw gRPC calls of the standard services: grpc.health.v1.Health/Check ("SERVING", ...) and the
// service names listed by grpc.reflection.v1alpha.
std::string HealthStatus(const std::string& address, const std::string& service);
std::string ReflectionServiceList(const std::string& address);

}  // namespace sgalign::service::testing
