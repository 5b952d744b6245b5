// What every process that speaks vigil's API shares about who may speak:
// the bearer token and the optional TLS settings.
//
// A token is configured by a file (`--token-file FILE`, else the
// environment variable VIGIL_TOKEN_FILE) or by the variable VIGIL_TOKEN
// itself; vigild, vigil-worker and vigil read it from the same places, so
// one exported variable sets up a shell. On the wire it travels as gRPC
// metadata and as the HTTP header of the REST API, both
// `authorization: Bearer TOKEN`.
//
// TLS is gRPC's own: vigild takes a certificate and key, clients the CA
// certificate that signed it (`--tls-ca FILE`, else VIGIL_TLS_CA).
#pragma once

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>
#include <string_view>

#include "core/status.h"

namespace vigil {

// The token from `token_file` when given, else from $VIGIL_TOKEN_FILE,
// else $VIGIL_TOKEN; "" when none is configured. Surrounding whitespace is
// dropped. An unreadable or empty file, or a token with characters other
// than visible ASCII, is an error naming its source.
Result<std::string> LoadToken(const std::string& token_file);

// "Bearer TOKEN", the value of the authorization header.
std::string BearerValue(const std::string& token);

// Whether an authorization header value carries `token`. Compares in time
// independent of where the values differ.
bool BearerMatches(std::string_view header_value, const std::string& token);

// Channel credentials for a client: TLS trusting the CA in `ca_file` (else
// $VIGIL_TLS_CA) when one is given, insecure otherwise.
Result<std::shared_ptr<grpc::ChannelCredentials>> ClientChannelCredentials(const std::string& ca_file);

// Server credentials: TLS from PEM files when both are given, insecure when
// neither is; one without the other is an error.
Result<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(const std::string& cert_file,
                                                                   const std::string& key_file);

}  // namespace vigil
