#include "server/http_message.h"

#include <cstdint>

namespace vigil::server::http {

namespace {

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

void AppendUtf8(std::uint32_t cp, std::string& out) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

}  // namespace

std::string Request::get_header_value(const std::string& name) const {
  auto it = headers.find(name);
  return it == headers.end() ? std::string() : it->second;
}

std::string Request::get_param_value(const std::string& name) const {
  auto it = params.find(name);
  return it == params.end() ? std::string() : it->second;
}

bool Request::is_multipart_form_data() const {
  return get_header_value("Content-Type").rfind("multipart/form-data", 0) == 0;
}

std::string Response::get_header_value(const std::string& name) const {
  auto it = headers.find(name);
  return it == headers.end() ? std::string() : it->second;
}

void Response::set_header(const std::string& name, const std::string& value) {
  headers.erase(name);
  headers.emplace(name, value);
}

void Response::set_content(std::string text, const std::string& content_type) {
  body = std::move(text);
  set_header("Content-Type", content_type);
  content_length_ = 0;
  content_provider_ = nullptr;
  is_chunked_content_provider_ = false;
}

void Response::set_content_provider(std::size_t length, const std::string& content_type, ContentProvider provider) {
  set_header("Content-Type", content_type);
  content_length_ = length;
  if (length > 0) content_provider_ = std::move(provider);
  is_chunked_content_provider_ = false;
}

void Response::set_chunked_content_provider(const std::string& content_type, ChunkedContentProvider provider) {
  set_header("Content-Type", content_type);
  content_length_ = 0;
  content_provider_ = [provider = std::move(provider)](std::size_t offset, std::size_t, DataSink& sink) {
    return provider(offset, sink);
  };
  is_chunked_content_provider_ = true;
}

std::string DecodeUrl(const std::string& s, bool plus_is_space) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 1 < s.size() && s[i + 1] == 'u' && i + 5 < s.size()) {
      std::uint32_t cp = 0;
      bool ok = true;
      for (std::size_t k = i + 2; k < i + 6; ++k) {
        const int v = HexValue(s[k]);
        if (v < 0) ok = false;
        cp = cp * 16 + static_cast<std::uint32_t>(v < 0 ? 0 : v);
      }
      if (ok) {
        AppendUtf8(cp, out);
        i += 5;
        continue;
      }
    }
    if (s[i] == '%' && i + 2 < s.size() && HexValue(s[i + 1]) >= 0 && HexValue(s[i + 2]) >= 0) {
      out += static_cast<char>(HexValue(s[i + 1]) * 16 + HexValue(s[i + 2]));
      i += 2;
    } else if (plus_is_space && s[i] == '+') {
      out += ' ';
    } else {
      out += s[i];
    }
  }
  return out;
}

void ParseQuery(const std::string& query, Params& params) {
  std::size_t start = 0;
  while (start <= query.size()) {
    std::size_t end = query.find('&', start);
    if (end == std::string::npos) end = query.size();
    const std::string pair = query.substr(start, end - start);
    if (!pair.empty()) {
      const auto eq = pair.find('=');
      const std::string key = pair.substr(0, eq);
      const std::string value = eq == std::string::npos ? "" : pair.substr(eq + 1);
      params.emplace(DecodeUrl(key, true), DecodeUrl(value, true));
    }
    start = end + 1;
  }
}

}  // namespace vigil::server::http
