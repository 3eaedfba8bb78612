#include "client/lib/alignment_client.h"

#include <fstream>
#include <sstream>

#include <google/protobuf/util/time_util.h>
#include <grpcpp/grpcpp.h>

#include "proto/scene_graph_proto.h"
#include "sgalign/v1/sgalign.grpc.pb.h"

namespace sgalign::client {
namespace {

Status FromGrpc(const grpc::Status& s) {
  if (s.ok()) return Status::Ok();
  return {static_cast<StatusCode>(s.error_code()), s.error_message()};
}

google::protobuf::Duration ToDuration(std::chrono::milliseconds ms) {
  return google::protobuf::util::TimeUtil::MillisecondsToDuration(ms.count());
}

class GrpcAlignmentClient final : public AlignmentClient {
 public:
  GrpcAlignmentClient(std::shared_ptr<grpc::Channel> channel, ClientOptions options)
      : stub_(v1::SceneAlignment::NewStub(channel)), options_(std::move(options)) {}

  StatusOr<v1::UploadSceneResponse> UploadScene(const SceneGraph& scene) override {
    v1::UploadSceneRequest request;
    SceneToProto(scene, request.mutable_scene());
    return Unary<v1::UploadSceneResponse>(request, &v1::SceneAlignment::Stub::UploadScene);
  }

  StatusOr<v1::GetSceneResponse> GetScene(const std::string& scene_ref,
                                          bool include_scene) override {
    v1::GetSceneRequest request;
    request.set_scene_ref(scene_ref);
    request.set_include_scene(include_scene);
    return Unary<v1::GetSceneResponse>(request, &v1::SceneAlignment::Stub::GetScene);
  }

  StatusOr<v1::Job> Submit(const v1::JobSpec& spec, const SubmitOptions& options) override {
    v1::SubmitJobRequest request;
    *request.mutable_spec() = spec;
    request.set_idempotency_key(options.idempotency_key);
    if (options.job_timeout) *request.mutable_timeout() = ToDuration(*options.job_timeout);
    return Unary<v1::Job>(request, &v1::SceneAlignment::Stub::SubmitJob);
  }

  StatusOr<v1::Job> GetJob(const std::string& job_id) override {
    v1::GetJobRequest request;
    request.set_job_id(job_id);
    return Unary<v1::Job>(request, &v1::SceneAlignment::Stub::GetJob);
  }

  StatusOr<v1::Job> CancelJob(const std::string& job_id) override {
    v1::CancelJobRequest request;
    request.set_job_id(job_id);
    return Unary<v1::Job>(request, &v1::SceneAlignment::Stub::CancelJob);
  }

  StatusOr<v1::ListJobsResponse> ListJobs(const ListOptions& options) override {
    v1::ListJobsRequest request;
    request.set_state(options.state);
    request.set_kind(options.kind);
    request.set_page_size(options.page_size);
    request.set_page_token(options.page_token);
    return Unary<v1::ListJobsResponse>(request, &v1::SceneAlignment::Stub::ListJobs);
  }

  StatusOr<v1::Job> WaitJob(const std::string& job_id, std::chrono::milliseconds timeout) override {
    v1::WaitJobRequest request;
    request.set_job_id(job_id);
    *request.mutable_timeout() = ToDuration(timeout);
    // The call outlives the wait a little, so a timed-out wait returns the job, not an error.
    return Unary<v1::Job>(request, &v1::SceneAlignment::Stub::WaitJob,
                          timeout + std::chrono::seconds(10));
  }

  StatusOr<v1::Job> Follow(const std::string& job_id,
                           const std::function<void(const v1::Job&)>& on_update,
                           std::chrono::milliseconds timeout) override {
    grpc::ClientContext context;
    Prepare(&context, timeout);
    v1::StreamJobProgressRequest request;
    request.set_job_id(job_id);
    auto reader = stub_->StreamJobProgress(&context, request);
    v1::Job job;
    std::optional<v1::Job> last;
    while (reader->Read(&job)) {
      if (on_update) on_update(job);
      last = job;
    }
    SGALIGN_RETURN_IF_ERROR(FromGrpc(reader->Finish()));
    if (!last) return Internal("the progress stream of job {} ended without a snapshot", job_id);
    return *last;
  }

  StatusOr<v1::AlignResult> Align(const v1::AlignJob& job,
                                  std::chrono::milliseconds timeout) override {
    return Unary<v1::AlignResult>(job, &v1::SceneAlignment::Stub::Align, timeout);
  }
  StatusOr<v1::OverlapResult> CheckOverlap(const v1::OverlapJob& job,
                                           std::chrono::milliseconds timeout) override {
    return Unary<v1::OverlapResult>(job, &v1::SceneAlignment::Stub::CheckOverlap, timeout);
  }
  StatusOr<v1::RegistrationResult> Register(const v1::RegisterJob& job,
                                            std::chrono::milliseconds timeout) override {
    return Unary<v1::RegistrationResult>(job, &v1::SceneAlignment::Stub::Register, timeout);
  }
  StatusOr<v1::ChangesResult> DetectChanges(const v1::ChangesJob& job,
                                            std::chrono::milliseconds timeout) override {
    return Unary<v1::ChangesResult>(job, &v1::SceneAlignment::Stub::DetectChanges, timeout);
  }
  StatusOr<v1::LocalizeResult> Localize(const v1::LocalizeJob& job,
                                        std::chrono::milliseconds timeout) override {
    return Unary<v1::LocalizeResult>(job, &v1::SceneAlignment::Stub::Localize, timeout);
  }

 private:
  void Prepare(grpc::ClientContext* context, std::chrono::milliseconds timeout) const {
    context->set_deadline(std::chrono::system_clock::now() + timeout);
    if (!options_.token.empty()) context->AddMetadata("authorization", "Bearer " + options_.token);
  }

  template <typename Response, typename Request, typename Method>
  StatusOr<Response> Unary(const Request& request, Method method,
                           std::optional<std::chrono::milliseconds> timeout = std::nullopt) {
    grpc::ClientContext context;
    Prepare(&context, timeout.value_or(options_.call_timeout));
    Response response;
    SGALIGN_RETURN_IF_ERROR(FromGrpc((stub_.get()->*method)(&context, request, &response)));
    return response;
  }

  std::unique_ptr<v1::SceneAlignment::Stub> stub_;
  const ClientOptions options_;
};

}  // namespace

StatusOr<std::unique_ptr<AlignmentClient>> AlignmentClient::Connect(const ClientOptions& options) {
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (options.tls || !options.tls_ca_file.empty()) {
    grpc::SslCredentialsOptions ssl;
    if (!options.tls_ca_file.empty()) {
      std::ifstream in(options.tls_ca_file);
      if (!in) return InvalidArgument("cannot read the CA file {}", options.tls_ca_file);
      std::ostringstream pem;
      pem << in.rdbuf();
      ssl.pem_root_certs = pem.str();
    }
    credentials = grpc::SslCredentials(ssl);
  }
  grpc::ChannelArguments args;
  const int max_bytes = static_cast<int>(std::min<std::size_t>(options.max_message_bytes, INT32_MAX));
  args.SetMaxReceiveMessageSize(max_bytes);
  args.SetMaxSendMessageSize(max_bytes);
  auto channel = grpc::CreateCustomChannel(options.server, credentials, args);
  return std::unique_ptr<AlignmentClient>(
      std::make_unique<GrpcAlignmentClient>(std::move(channel), options));
}

v1::SceneInput SceneByRef(const std::string& scene_ref) {
  v1::SceneInput input;
  input.set_scene_ref(scene_ref);
  return input;
}

v1::SceneInput SceneInline(const SceneGraph& scene) {
  v1::SceneInput input;
  SceneToProto(scene, input.mutable_scene());
  return input;
}

v1::JobSpec AlignSpec(v1::SceneInput source, v1::SceneInput reference,
                      const v1::AlignOptions& options) {
  v1::JobSpec spec;
  *spec.mutable_align()->mutable_source() = std::move(source);
  *spec.mutable_align()->mutable_reference() = std::move(reference);
  *spec.mutable_align()->mutable_options() = options;
  return spec;
}

v1::JobSpec OverlapSpec(v1::SceneInput source, v1::SceneInput reference,
                        const v1::AlignOptions& options) {
  v1::JobSpec spec;
  *spec.mutable_overlap()->mutable_source() = std::move(source);
  *spec.mutable_overlap()->mutable_reference() = std::move(reference);
  *spec.mutable_overlap()->mutable_options() = options;
  return spec;
}

v1::JobSpec RegisterSpec(v1::SceneInput source, v1::SceneInput reference,
                         const v1::RegisterOptions& options) {
  v1::JobSpec spec;
  *spec.mutable_registration()->mutable_source() = std::move(source);
  *spec.mutable_registration()->mutable_reference() = std::move(reference);
  *spec.mutable_registration()->mutable_options() = options;
  return spec;
}

v1::JobSpec LocalizeInScene(v1::SceneInput scan, v1::SceneInput map,
                            const v1::LocalizeOptions& options) {
  v1::JobSpec spec;
  *spec.mutable_localize()->mutable_scan() = std::move(scan);
  *spec.mutable_localize()->mutable_map()->mutable_scene() = std::move(map);
  *spec.mutable_localize()->mutable_options() = options;
  return spec;
}

v1::JobSpec LocalizeInMosaic(v1::SceneInput scan, const std::string& mosaic_job_id,
                             const v1::LocalizeOptions& options) {
  v1::JobSpec spec;
  *spec.mutable_localize()->mutable_scan() = std::move(scan);
  spec.mutable_localize()->mutable_map()->set_mosaic_job_id(mosaic_job_id);
  *spec.mutable_localize()->mutable_options() = options;
  return spec;
}

v1::JobSpec ChangesSpec(v1::SceneInput reference, v1::SceneInput rescan,
                        const v1::ChangeDetectionOptions& options) {
  v1::JobSpec spec;
  *spec.mutable_changes()->mutable_reference() = std::move(reference);
  *spec.mutable_changes()->mutable_rescan() = std::move(rescan);
  *spec.mutable_changes()->mutable_options() = options;
  return spec;
}

v1::JobSpec MosaicSpec(std::vector<v1::SceneInput> scenes, const v1::MosaicOptions& options) {
  v1::JobSpec spec;
  for (v1::SceneInput& s : scenes) *spec.mutable_mosaic()->add_scenes() = std::move(s);
  *spec.mutable_mosaic()->mutable_options() = options;
  return spec;
}

}  // namespace sgalign::client
