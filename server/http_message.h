// An HTTP request and response as the REST routes see them, apart from
// the transport that reads and writes them (server/rest_server.h). Plain
// structs: a route reads the request's decoded path, its query values and
// headers, and fills the response with a status, headers and either a
// body held in memory or a content provider the transport calls as the
// socket takes the bytes (a known length, or chunked until the provider
// says it is done).
#pragma once

#include <strings.h>

#include <cstddef>
#include <functional>
#include <map>
#include <regex>
#include <string>

namespace vigil::server::http {

struct CaseInsensitiveLess {
  bool operator()(const std::string& a, const std::string& b) const { return strcasecmp(a.c_str(), b.c_str()) < 0; }
};
// Header names compare without case (RFC 9110, 5.1).
using Headers = std::multimap<std::string, std::string, CaseInsensitiveLess>;
using Params = std::multimap<std::string, std::string>;

// Where a content provider writes: write() is false once the client has
// gone (the provider then returns false); done() ends a chunked body.
struct DataSink {
  std::function<bool(const char* data, std::size_t n)> write;
  std::function<void()> done;
};
// Writes the bytes from `offset` on (at most `length` of them for a body
// of known length; `length` is 0 for a chunked one); false cuts the
// response short (a chunked one then has no last chunk: the client sees
// that it is not whole).
using ContentProvider = std::function<bool(std::size_t offset, std::size_t length, DataSink& sink)>;
using ChunkedContentProvider = std::function<bool(std::size_t offset, DataSink& sink)>;
// A POST's body, piece by piece (decoded: chunk framing and gzip removed):
// the reader calls the receiver with each piece until the body is in
// (true), the receiver says stop, or a limit or an error cuts it (false).
using ContentReceiver = std::function<bool(const char* data, std::size_t n)>;
using ContentReader = std::function<bool(ContentReceiver receiver)>;

struct Request {
  std::string method;  // "GET", "HEAD", "POST", ...
  std::string path;    // %-decoded, without the query
  Headers headers;
  Params params;       // the query's values, %-decoded ('+' is a space)
  std::string body;    // a POST's, once read (RestApi reads it after the token check)
  std::smatch matches;  // the route's pattern against `path`

  bool has_header(const std::string& name) const { return headers.count(name) > 0; }
  // The first value of `name`, or "".
  std::string get_header_value(const std::string& name) const;
  bool has_param(const std::string& name) const { return params.count(name) > 0; }
  std::string get_param_value(const std::string& name) const;
  bool is_multipart_form_data() const;
};

struct Response {
  int status = -1;  // -1: not set (200 once a route answered, 404 if none did)
  Headers headers;
  std::string body;
  // A provider's body: its length (0 when chunked) and the provider.
  std::size_t content_length_ = 0;
  ContentProvider content_provider_;
  bool is_chunked_content_provider_ = false;

  bool has_header(const std::string& name) const { return headers.count(name) > 0; }
  std::string get_header_value(const std::string& name) const;
  // Replaces any value `name` had.
  void set_header(const std::string& name, const std::string& value);
  void set_content(std::string body, const std::string& content_type);
  void set_content_provider(std::size_t length, const std::string& content_type, ContentProvider provider);
  void set_chunked_content_provider(const std::string& content_type, ChunkedContentProvider provider);
};

// %XX (and %uXXXX, as UTF-8) decoded; '+' as a space when `plus_is_space`.
std::string DecodeUrl(const std::string& s, bool plus_is_space);
// "a=1&b=x%20y" into `params`.
void ParseQuery(const std::string& query, Params& params);

}  // namespace vigil::server::http
