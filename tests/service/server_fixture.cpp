#include "tests/service/server_fixture.h"

#include <future>

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

namespace sgalign::service::testing {
namespace {

grpc::ByteBuffer Bytes(const std::string& s) {
  grpc::Slice slice(s);
  return grpc::ByteBuffer(&slice, 1);
}

std::string Text(const grpc::ByteBuffer& buffer) {
  std::vector<grpc::Slice> slices;
  (void)buffer.Dump(&slices);
  std::string out;
  for (const grpc::Slice& s : slices) out.append(reinterpret_cast<const char*>(s.begin()), s.size());
  return out;
}

ServerBackendFactory& BackendFactory() {
  static ServerBackendFactory factory;
  return factory;
}

}  // namespace

void SetServerBackendFactory(ServerBackendFactory factory) {
  BackendFactory() = std::move(factory);
}

ServiceBackend MakeServerBackend(const EmbeddedQueueOptions& queue) {
  return BackendFactory() ? BackendFactory()(queue) : NewEmbeddedBackend(queue, {});
}

void ServerFixture::Configure(
    std::function<void(AlignmentServerOptions*, EmbeddedQueueOptions*)> change) {
  change_ = std::move(change);
}

AlignmentServer& ServerFixture::Server() {
  if (server_) return *server_;
  AlignmentServerOptions options;
  options.grpc = {"127.0.0.1", 0};
  options.rest = ListenAddress{"127.0.0.1", 0};
  options.worker_slots = 2;
  options.worker.worker_id = "e2e-worker";
  options.worker.dequeue_wait = std::chrono::milliseconds(20);
  options.worker.monitor_interval = std::chrono::milliseconds(10);
  options.worker.retry_backoff = std::chrono::milliseconds(1);
  options.api.watch_poll_interval = std::chrono::milliseconds(5);
  options.rest_threads = 8;
  EmbeddedQueueOptions queue;
  if (change_) change_(&options, &queue);
  backend_ = std::make_unique<ServiceBackend>(BackendFactory() ? BackendFactory()(queue)
                                                               : NewEmbeddedBackend(queue, {}));
  server_ = std::make_unique<AlignmentServer>(*backend_, &pipeline_, std::move(options));
  Status started = server_->Start();
  EXPECT_TRUE(started.ok()) << started.ToString();
  return *server_;
}

std::unique_ptr<client::AlignmentClient> ServerFixture::Client(const std::string& token) {
  client::ClientOptions options;
  options.server = GrpcAddress();
  options.token = token;
  options.call_timeout = std::chrono::seconds(60);
  return std::move(client::AlignmentClient::Connect(options)).value();
}

std::string ServerFixture::GrpcAddress() {
  return "127.0.0.1:" + std::to_string(Server().grpc_port());
}

int ServerFixture::RestPort() { return Server().rest_port(); }

void ServerFixture::TearDown() {
  pipeline_.Open();  // a test may leave calls waiting at the gate
  if (server_) server_->Shutdown(std::chrono::milliseconds(100));
  server_.reset();
  backend_.reset();
}

std::string HealthStatus(const std::string& address, const std::string& service) {
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  // HealthCheckRequest{service = 1}
  const grpc::ByteBuffer request =
      Bytes(std::string("\x0a", 1) + static_cast<char>(service.size()) + service);
  grpc::ByteBuffer response;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request,
                 &response, [&done](grpc::Status s) { done.set_value(s); });
  const grpc::Status status = done.get_future().get();
  if (!status.ok()) return "error " + std::to_string(status.error_code());
  const std::string bytes = Text(response);  // HealthCheckResponse{status = 1}
  if (bytes == std::string("\x08\x01", 2)) return "SERVING";
  if (bytes == std::string("\x08\x02", 2)) return "NOT_SERVING";
  return "UNKNOWN";
}

std::string ReflectionServiceList(const std::string& address) {
  auto channel = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  grpc::CompletionQueue cq;
  auto call = stub.PrepareCall(
      &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag = nullptr;
  bool ok = false;
  auto step = [&](int id) {
    EXPECT_TRUE(cq.Next(&tag, &ok));
    EXPECT_EQ(tag, reinterpret_cast<void*>(static_cast<std::intptr_t>(id)));
    return ok;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  if (!step(1)) return "";
  call->Write(Bytes(std::string("\x3a\x00", 2)), reinterpret_cast<void*>(2));  // list_services
  if (!step(2)) return "";
  call->WritesDone(reinterpret_cast<void*>(3));
  step(3);
  grpc::ByteBuffer response;
  call->Read(&response, reinterpret_cast<void*>(4));
  const bool got = step(4);
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  step(5);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return got ? Text(response) : "";
}

}  // namespace sgalign::service::testing
