// Admission by token (server/auth.h), called directly: a null context (an
// in-process call) is admitted only inside an InProcessAdmission on the
// calling thread, whether or not a token is configured.
#include "server/auth.h"

#include <gtest/gtest.h>

#include <string>
#include <thread>

namespace vigil::server {
namespace {

// Admit(nullptr) must not be OK for any caller: an in-process path that
// forgot its own token check would be waved through. A null context is
// admitted only inside an InProcessAdmission, token or not.
TEST(AdmitTest, ANullContextIsAdmittedOnlyInsideAnInProcessAdmission) {
  for (const std::string token : {"", "secret"}) {
    EXPECT_EQ(AdmitCall(nullptr, token).error_code(), grpc::StatusCode::UNAUTHENTICATED) << "token '" << token << "'";
    {
      InProcessAdmission admitted;
      EXPECT_TRUE(AdmitCall(nullptr, token).ok());
      {
        InProcessAdmission nested;
      }
      EXPECT_TRUE(AdmitCall(nullptr, token).ok()) << "a nested admission ended the outer one";
    }
    EXPECT_EQ(AdmitCall(nullptr, token).error_code(), grpc::StatusCode::UNAUTHENTICATED) << "token '" << token << "'";
    // And on another thread, none is held.
    InProcessAdmission here;
    grpc::StatusCode there = grpc::StatusCode::OK;
    std::thread([&] { there = AdmitCall(nullptr, token).error_code(); }).join();
    EXPECT_EQ(there, grpc::StatusCode::UNAUTHENTICATED);
  }
}

}  // namespace
}  // namespace vigil::server
