// The token is compared by BearerMatches (proto/rpc_credentials.h), in
// time that does not depend on where it differs. The in-process admission
// is a thread-local flag, not a parameter, so that no caller can admit a
// call by passing something: only holding an InProcessAdmission does.
#include "server/auth.h"

#include <string_view>

#include "proto/rpc_credentials.h"

namespace vigil::server {
namespace {
thread_local bool t_in_process_admitted = false;
}  // namespace

InProcessAdmission::InProcessAdmission() : outer_(t_in_process_admitted) { t_in_process_admitted = true; }
InProcessAdmission::~InProcessAdmission() { t_in_process_admitted = outer_; }

grpc::Status AdmitCall(const grpc::ServerContext* ctx, const std::string& token) {
  if (ctx == nullptr) {
    return t_in_process_admitted ? grpc::Status::OK
                                 : grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "unauthenticated");
  }
  if (token.empty()) return grpc::Status::OK;
  const auto& md = ctx->client_metadata();
  auto it = md.find("authorization");
  if (it != md.end() && BearerMatches(std::string_view(it->second.data(), it->second.size()), token)) {
    return grpc::Status::OK;
  }
  return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "unauthenticated");
}

}  // namespace vigil::server
