// The gRPC adapter of AlignmentApi: sgalign.v1.SceneAlignment on the callback API. Thin: each
// method authenticates (the token names the call's tenant), calls AlignmentApi for that tenant, turns the sgalign::Status into a grpc::Status with
// the same code, and counts the request (sgalign_requests_total{rpc,code}). Waiting RPCs
// (WaitJob, StreamJobProgress, Align, CheckOverlap, Register, Localize, DetectChanges) are
// reactors driven by the JobWatcher, so no gRPC thread blocks; they honour the call's deadline
// and the client's cancellation (a synchronous call's job is cancelled when its call ends first).
//
// Thread-safety: gRPC calls the methods from its threads concurrently; the service holds no
// mutable state of its own. Ownership: the API, the authenticator and the metrics (may be null)
// are borrowed and must outlive the server.
#pragma once

#include <grpcpp/grpcpp.h>

#include "service/api/alignment_api.h"
#include "service/api/token_auth.h"
#include "service/metrics/service_metrics.h"
#include "sgalign/v1/sgalign.grpc.pb.h"

namespace sgalign::service {

grpc::Status ToGrpcStatus(const Status& status);

class SceneAlignmentGrpcService final : public v1::SceneAlignment::CallbackService {
 public:
  SceneAlignmentGrpcService(AlignmentApi& api, const TokenAuthenticator& auth,
                            ServiceMetrics* metrics);

  grpc::ServerUnaryReactor* UploadScene(grpc::CallbackServerContext* context,
                                        const v1::UploadSceneRequest* request,
                                        v1::UploadSceneResponse* response) override;
  grpc::ServerUnaryReactor* GetScene(grpc::CallbackServerContext* context,
                                     const v1::GetSceneRequest* request,
                                     v1::GetSceneResponse* response) override;
  grpc::ServerUnaryReactor* SubmitJob(grpc::CallbackServerContext* context,
                                      const v1::SubmitJobRequest* request,
                                      v1::Job* response) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext* context,
                                   const v1::GetJobRequest* request, v1::Job* response) override;
  grpc::ServerUnaryReactor* WaitJob(grpc::CallbackServerContext* context,
                                    const v1::WaitJobRequest* request, v1::Job* response) override;
  grpc::ServerWriteReactor<v1::Job>* StreamJobProgress(
      grpc::CallbackServerContext* context, const v1::StreamJobProgressRequest* request) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext* context,
                                      const v1::CancelJobRequest* request,
                                      v1::Job* response) override;
  grpc::ServerUnaryReactor* ListJobs(grpc::CallbackServerContext* context,
                                     const v1::ListJobsRequest* request,
                                     v1::ListJobsResponse* response) override;
  grpc::ServerUnaryReactor* Align(grpc::CallbackServerContext* context,
                                  const v1::AlignJob* request,
                                  v1::AlignResult* response) override;
  grpc::ServerUnaryReactor* CheckOverlap(grpc::CallbackServerContext* context,
                                         const v1::OverlapJob* request,
                                         v1::OverlapResult* response) override;
  grpc::ServerUnaryReactor* Register(grpc::CallbackServerContext* context,
                                     const v1::RegisterJob* request,
                                     v1::RegistrationResult* response) override;
  grpc::ServerUnaryReactor* Localize(grpc::CallbackServerContext* context,
                                     const v1::LocalizeJob* request,
                                     v1::LocalizeResult* response) override;
  grpc::ServerUnaryReactor* DetectChanges(grpc::CallbackServerContext* context,
                                          const v1::ChangesJob* request,
                                          v1::ChangesResult* response) override;

 private:
  // The tenant of the call's token (TokenAuthenticator::Check).
  StatusOr<std::string> Authenticate(grpc::CallbackServerContext* context) const;
  template <typename Response, typename Call>
  grpc::ServerUnaryReactor* Unary(const char* rpc, grpc::CallbackServerContext* context,
                                  Response* response, Call call);
  grpc::ServerUnaryReactor* SyncCall(const char* rpc, grpc::CallbackServerContext* context,
                                     v1::JobSpec spec,
                                     std::function<void(v1::JobResult&)> deliver);

  AlignmentApi& api_;
  const TokenAuthenticator& auth_;
  ServiceMetrics* const metrics_;
};

}  // namespace sgalign::service
