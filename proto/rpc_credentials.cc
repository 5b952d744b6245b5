#include "proto/rpc_credentials.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vigil {
namespace {

Result<std::string> ReadFile(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound(std::string(what) + " " + path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::IoError(std::string(what) + " " + path + ": read error");
  return ss.str();
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

const char* Env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : nullptr;
}

}  // namespace

Result<std::string> LoadToken(const std::string& token_file) {
  std::string token, source;
  if (!token_file.empty() || Env("VIGIL_TOKEN_FILE")) {
    const std::string path = !token_file.empty() ? token_file : Env("VIGIL_TOKEN_FILE");
    source = "token file " + path;
    auto text = ReadFile(path, "token file");
    if (!text.ok()) return text.status();
    token = Trim(text.value());
    if (token.empty()) return Status::InvalidArgument(source + ": is empty");
  } else if (const char* v = Env("VIGIL_TOKEN")) {
    source = "VIGIL_TOKEN";
    token = Trim(v);
  }
  for (char c : token) {
    if (c < 0x21 || c > 0x7e) {
      return Status::InvalidArgument(source + ": the token may hold only visible ASCII characters");
    }
  }
  return token;
}

std::string BearerValue(const std::string& token) { return "Bearer " + token; }

bool BearerMatches(std::string_view header_value, const std::string& token) {
  const std::string want = BearerValue(token);
  // Length differences leak only the length; the bytes are compared in full.
  unsigned diff = header_value.size() != want.size();
  for (std::size_t i = 0; i < want.size(); ++i) {
    const char got = i < header_value.size() ? header_value[i] : '\0';
    diff |= static_cast<unsigned char>(got ^ want[i]);
  }
  return diff == 0;
}

Result<std::shared_ptr<grpc::ChannelCredentials>> ClientChannelCredentials(const std::string& ca_file) {
  std::string path = ca_file;
  if (path.empty() && Env("VIGIL_TLS_CA")) path = Env("VIGIL_TLS_CA");
  if (path.empty()) return grpc::InsecureChannelCredentials();
  auto pem = ReadFile(path, "TLS CA certificate");
  if (!pem.ok()) return pem.status();
  grpc::SslCredentialsOptions o;
  o.pem_root_certs = pem.value();
  return grpc::SslCredentials(o);
}

Result<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(const std::string& cert_file,
                                                                   const std::string& key_file) {
  if (cert_file.empty() && key_file.empty()) return grpc::InsecureServerCredentials();
  if (cert_file.empty() || key_file.empty()) {
    return Status::InvalidArgument("--tls-cert and --tls-key go together: give both or neither");
  }
  auto cert = ReadFile(cert_file, "TLS certificate");
  if (!cert.ok()) return cert.status();
  auto key = ReadFile(key_file, "TLS key");
  if (!key.ok()) return key.status();
  grpc::SslServerCredentialsOptions o;
  o.pem_key_cert_pairs.push_back({key.value(), cert.value()});
  return grpc::SslServerCredentials(o);
}

}  // namespace vigil
