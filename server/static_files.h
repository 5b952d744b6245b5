// StaticFiles: the web page's files (--web-root), served on the REST port
// without the token. Its contract:
//   - only regular files whose real path is inside the real web root are
//     served: a path is resolved with every symlink followed (realpath) and
//     refused unless it stays inside the root, and the opened file's own
//     path (/proc/self/fd) is checked again, so a symlink swapped in
//     between changes nothing. A '..' segment, a hidden name (".git") or
//     anything outside the root is a 404, the same answer as a missing
//     file, so nothing says what exists outside;
//   - bodies are streamed from the open file, 64 KiB at a time, as the
//     client reads them: a response costs that buffer whatever the file's
//     size or the request. A whole file goes out gzip-compressed (chunked)
//     when the client takes gzip and the type compresses;
//   - Range: a single byte range (first-last, first-, -suffix) is a 206
//     with Content-Range; one that starts past the end a 416 with
//     Content-Range: bytes */SIZE; a Range that is not byte ranges a 416;
//     several ranges (or an If-Range, whose validator vigild never issues)
//     get the whole file, 200, as RFC 9110 allows. A response is never
//     larger than the file;
//   - every answer (200, 206, 404, 416) carries the page's headers
//     (SetPageHeaders): the Content-Security-Policy, nosniff, no-cache.
// Paths with control characters are refused before any route (RestApi's
// pre-routing handler, with ControlCharacterIn).
#pragma once

#include "server/http_message.h"

#include <cstdint>
#include <memory>
#include <string>

#include "core/status.h"

namespace vigil::server {

// The page's security headers: Content-Security-Policy (this origin's
// scripts, styles and images only; inline styles for uPlot; blob: and
// data: images the page draws), X-Content-Type-Options: nosniff and
// Cache-Control: no-cache. Headers already set are left as they are.
void SetPageHeaders(http::Response& res);
// The Content-Security-Policy the page gets.
extern const char* const kPageCsp;

// A description of the first control character in `path` (C0, DEL, or a
// C1 one encoded as UTF-8), e.g. "byte 0x00 at offset 11"; "" if none.
std::string ControlCharacterIn(const std::string& path);

// What a Range header asks of a file of `size` bytes.
struct ByteRange {
  enum class Kind {
    kWhole,          // no Range, several ranges, or an If-Range: the whole file
    kOne,            // bytes first..last (inclusive), within the file
    kUnsatisfiable,  // starts at or past the end (or the file is empty)
    kMalformed,      // not "bytes=" byte ranges
  };
  Kind kind = Kind::kWhole;
  std::uint64_t first = 0, last = 0;
};
ByteRange ParseRange(const std::string& header, std::uint64_t size);

// The Content-Type of a file name, by its extension (lower-cased):
// text/javascript for .js and .mjs, text/html for .html, ...;
// application/octet-stream when unknown.
std::string MimeTypeOf(const std::string& path);

class StaticFiles {
 public:
  // `root` is resolved once, here; ok() says whether it is a folder.
  explicit StaticFiles(const std::string& root);

  bool ok() const { return !root_.empty(); }
  const std::string& root() const { return root_; }

  // An open regular file inside the root, or NotFound (for a missing
  // file, a folder, a '..' segment, a hidden name, or one that resolves
  // outside the root; `path` is decoded, as the server gives it). A path
  // ending in '/' means its index.html.
  struct File {
    int fd = -1;
    std::uint64_t size = 0;
    std::string type;  // Content-Type
    File() = default;
    File(const File&) = delete;
    File& operator=(const File&) = delete;
    ~File();
  };
  Result<std::shared_ptr<File>> Open(const std::string& path) const;

  // Answers a GET or HEAD of req.path: the file streamed (or the range
  // asked for), or the error in the REST API's JSON shape; always with
  // SetPageHeaders.
  void Serve(const http::Request& req, http::Response& res) const;

 private:
  std::string root_;  // real path, no trailing '/'; empty if unusable
};

}  // namespace vigil::server
