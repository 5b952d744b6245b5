// Admission: whether a call may proceed, by the bearer token vigild was
// given (--token-file or VIGIL_TOKEN). A gRPC call is admitted when no
// token is configured or its "authorization" metadata carries it.
//
// A null context is an in-process call (the REST API calling the services
// directly): it is admitted only inside an InProcessAdmission on the
// calling thread, which the REST API holds once it has checked the
// request's own header, so that a path that forgot its check is refused
// rather than waved through. Refusals are UNAUTHENTICATED and say nothing
// more. Both are thread-safe (the admission is per thread).
#pragma once

#include <grpcpp/grpcpp.h>

#include <string>

namespace vigil::server {

// OK when the call may proceed under `token` ("" : no authentication).
grpc::Status AdmitCall(const grpc::ServerContext* ctx, const std::string& token);

// While one lives, AdmitCall(nullptr, ...) on this thread is OK. Nests.
class InProcessAdmission {
 public:
  InProcessAdmission();
  ~InProcessAdmission();
  InProcessAdmission(const InProcessAdmission&) = delete;
  InProcessAdmission& operator=(const InProcessAdmission&) = delete;

 private:
  bool outer_;
};

}  // namespace vigil::server
