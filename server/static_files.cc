// The page's files, served from open file descriptors: the path is resolved
// against the real web root (realpath, then the opened file's own path
// checked), and the body is a content provider reading the file 64 KiB at
// a time as the socket takes it, so a response never holds more than one
// buffer, and a Range is one range or none (a server that builds
// multi-range bodies in memory makes 149 MB of 1,024 ranges of a 145 kB
// script, per request).
#include "server/static_files.h"

#include <fcntl.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "server/rest_util.h"

namespace vigil::server {

const char* const kPageCsp =
    "default-src 'self'; img-src 'self' blob: data:; style-src 'self' 'unsafe-inline'; "
    "object-src 'none'; base-uri 'none'; frame-ancestors 'none'";

void SetPageHeaders(http::Response& res) {
  auto put = [&](const char* name, const char* value) {
    if (!res.has_header(name)) res.set_header(name, value);
  };
  put("Content-Security-Policy", kPageCsp);
  put("X-Content-Type-Options", "nosniff");
  put("Cache-Control", "no-cache");
}

std::string ControlCharacterIn(const std::string& path) {
  for (std::size_t i = 0; i < path.size(); ++i) {
    const auto c = static_cast<unsigned char>(path[i]);
    // C1 controls (U+0080..U+009F) are C2 80..C2 9F in UTF-8.
    const bool c1 = c == 0xC2 && i + 1 < path.size() && static_cast<unsigned char>(path[i + 1]) >= 0x80 &&
                    static_cast<unsigned char>(path[i + 1]) <= 0x9F;
    if (c < 0x20 || c == 0x7F || c1) {
      char buf[64];
      if (c1) {
        std::snprintf(buf, sizeof buf, "U+%04X at offset %zu", static_cast<unsigned char>(path[i + 1]), i);
      } else {
        std::snprintf(buf, sizeof buf, "byte 0x%02X at offset %zu", c, i);
      }
      return buf;
    }
  }
  return "";
}

namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Decimal digits only (no sign, no space), within uint64; false otherwise.
bool Digits(std::string_view s, std::uint64_t& out) {
  if (s.empty()) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool Compressible(const std::string& type) {
  return type.rfind("text/", 0) == 0 || type.rfind("application/json", 0) == 0 ||
         type.rfind("image/svg+xml", 0) == 0 || type.rfind("application/xml", 0) == 0;
}

constexpr std::size_t kChunk = 64 << 10;

}  // namespace

ByteRange ParseRange(const std::string& header, std::uint64_t size) {
  ByteRange out;
  std::string_view h = Trim(header);
  const auto eq = h.find('=');
  if (eq == std::string_view::npos || strncasecmp(h.data(), "bytes", 5) != 0 || Trim(h.substr(0, eq)).size() != 5) {
    out.kind = ByteRange::Kind::kMalformed;
    return out;
  }
  std::string_view specs = h.substr(eq + 1);
  if (specs.find(',') != std::string_view::npos) {
    // Several ranges: the whole file, if each is at least well formed.
    std::size_t start = 0;
    for (;;) {
      const auto comma = specs.find(',', start);
      const std::string_view one = Trim(specs.substr(start, comma == std::string_view::npos ? specs.npos : comma - start));
      const auto dash = one.find('-');
      std::uint64_t a = 0, b = 0;
      const bool ok = dash != std::string_view::npos &&
                      ((dash == 0 && Digits(one.substr(1), b)) ||
                       (dash > 0 && Digits(one.substr(0, dash), a) &&
                        (dash + 1 == one.size() || (Digits(one.substr(dash + 1), b) && b >= a))));
      // An empty element ("0-10,,20-30") is allowed by the grammar.
      if (!one.empty() && !ok) {
        out.kind = ByteRange::Kind::kMalformed;
        return out;
      }
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    out.kind = ByteRange::Kind::kWhole;
    return out;
  }
  const std::string_view one = Trim(specs);
  const auto dash = one.find('-');
  if (dash == std::string_view::npos) {
    out.kind = ByteRange::Kind::kMalformed;
    return out;
  }
  std::uint64_t first = 0, last = 0;
  if (dash == 0) {
    // The last N bytes.
    std::uint64_t n = 0;
    if (!Digits(one.substr(1), n)) {
      out.kind = ByteRange::Kind::kMalformed;
      return out;
    }
    if (n == 0 || size == 0) {
      out.kind = ByteRange::Kind::kUnsatisfiable;
      return out;
    }
    first = size - std::min(n, size);
    last = size - 1;
  } else {
    if (!Digits(one.substr(0, dash), first)) {
      out.kind = ByteRange::Kind::kMalformed;
      return out;
    }
    if (dash + 1 == one.size()) {
      last = UINT64_MAX;
    } else if (!Digits(one.substr(dash + 1), last) || last < first) {
      out.kind = ByteRange::Kind::kMalformed;
      return out;
    }
    if (first >= size) {
      out.kind = ByteRange::Kind::kUnsatisfiable;
      return out;
    }
    last = std::min(last, size - 1);
  }
  out.kind = ByteRange::Kind::kOne;
  out.first = first;
  out.last = last;
  return out;
}

std::string MimeTypeOf(const std::string& path) {
  const auto slash = path.rfind('/');
  const auto dot = path.rfind('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "application/octet-stream";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  static const std::pair<const char*, const char*> kTypes[] = {
      {"html", "text/html; charset=utf-8"},
      {"htm", "text/html; charset=utf-8"},
      {"js", "text/javascript; charset=utf-8"},
      {"mjs", "text/javascript; charset=utf-8"},
      {"css", "text/css; charset=utf-8"},
      {"txt", "text/plain; charset=utf-8"},
      {"md", "text/plain; charset=utf-8"},
      {"csv", "text/csv; charset=utf-8"},
      {"json", "application/json"},
      {"map", "application/json"},
      {"svg", "image/svg+xml"},
      {"png", "image/png"},
      {"jpg", "image/jpeg"},
      {"jpeg", "image/jpeg"},
      {"gif", "image/gif"},
      {"webp", "image/webp"},
      {"ico", "image/x-icon"},
      {"woff", "font/woff"},
      {"woff2", "font/woff2"},
      {"ttf", "font/ttf"},
      {"otf", "font/otf"},
      {"wasm", "application/wasm"},
      {"pdf", "application/pdf"},
  };
  for (const auto& [e, type] : kTypes) {
    if (ext == e) return type;
  }
  return "application/octet-stream";
}

StaticFiles::File::~File() {
  if (fd >= 0) ::close(fd);
}

StaticFiles::StaticFiles(const std::string& root) {
  char real[PATH_MAX];
  struct stat st{};
  if (root.empty() || !::realpath(root.c_str(), real) || ::stat(real, &st) != 0 || !S_ISDIR(st.st_mode)) return;
  root_ = real;
  if (root_ == "/") root_.clear();  // "/" + path below; the whole file system is never a web root
}

Result<std::shared_ptr<StaticFiles::File>> StaticFiles::Open(const std::string& path) const {
  const Status missing = Status::NotFound("path: no route GET " + path.substr(0, 200));
  if (!ok() || path.empty() || path[0] != '/') return missing;
  // Segment by segment: '..' is refused outright, whatever it would
  // resolve to (a client that means it sends the resolved path); hidden
  // names are not served.
  std::string rel;
  std::size_t start = 1;
  while (start <= path.size()) {
    auto end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    const std::string seg = path.substr(start, end - start);
    if (!seg.empty() && seg != ".") {
      if (seg[0] == '.') return missing;  // "..", ".git", ...
      rel += "/" + seg;
    }
    start = end + 1;
  }
  if (path.back() == '/') rel += "/index.html";
  if (rel.empty()) return missing;

  const std::string candidate = root_ + rel;
  char real[PATH_MAX];
  if (!::realpath(candidate.c_str(), real)) return missing;
  auto inside = [&](const std::string& p) { return p.size() > root_.size() && p.compare(0, root_.size(), root_) == 0 && p[root_.size()] == '/'; };
  if (!inside(real)) return missing;
  // O_NONBLOCK: opening a FIFO must not wait for a writer; O_NOFOLLOW:
  // the real path has no symlink left, unless one was swapped in.
  auto file = std::make_shared<File>();
  file->fd = ::open(real, O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (file->fd < 0) return missing;
  struct stat st{};
  if (::fstat(file->fd, &st) != 0 || !S_ISREG(st.st_mode)) return missing;
  // What was opened, as the kernel names it: inside the root still (a
  // folder on the way swapped for a symlink between realpath and open
  // would show here). Without /proc the realpath check stands alone.
  char opened[PATH_MAX];
  const std::string link = "/proc/self/fd/" + std::to_string(file->fd);
  const ssize_t n = ::readlink(link.c_str(), opened, sizeof opened - 1);
  if (n > 0 && !inside(std::string(opened, static_cast<std::size_t>(n)))) return missing;
  file->size = static_cast<std::uint64_t>(st.st_size);
  file->type = MimeTypeOf(rel);
  return file;
}

void StaticFiles::Serve(const http::Request& req, http::Response& res) const {
  SetPageHeaders(res);
  auto opened = Open(req.path);
  if (!opened.ok()) {
    SendError(res, grpc::StatusCode::NOT_FOUND, opened.status().message(), 404);
    return;
  }
  std::shared_ptr<File> file = std::move(opened).value();
  res.set_header("Accept-Ranges", "bytes");

  ByteRange range;
  if (req.has_header("Range") && !req.has_header("If-Range")) range = ParseRange(req.get_header_value("Range"), file->size);
  if (range.kind == ByteRange::Kind::kMalformed || range.kind == ByteRange::Kind::kUnsatisfiable) {
    res.set_header("Content-Range", "bytes */" + std::to_string(file->size));
    SendError(res,
              range.kind == ByteRange::Kind::kMalformed ? grpc::StatusCode::INVALID_ARGUMENT
                                                        : grpc::StatusCode::OUT_OF_RANGE,
              range.kind == ByteRange::Kind::kMalformed
                  ? "Range: not a byte range (bytes=FIRST-LAST, FIRST- or -SUFFIX)"
                  : "Range: starts past the end of the file (" + std::to_string(file->size) + " bytes)",
              416);
    return;
  }
  if (file->size == 0) {
    res.status = 200;
    res.set_content("", file->type);
    return;
  }

  // One buffer per response, kept with the file.
  auto buffer = std::make_shared<std::vector<char>>();
  auto read_at = [file, buffer](std::uint64_t at, std::size_t want) -> ssize_t {
    buffer->resize(kChunk);
    return ::pread(file->fd, buffer->data(), std::min(want, kChunk), static_cast<off_t>(at));
  };

  const bool whole = range.kind == ByteRange::Kind::kWhole;
  const bool gzip = whole && req.method == "GET" && Compressible(file->type) &&
                    req.get_header_value("Accept-Encoding").find("gzip") != std::string::npos;
  if (gzip) {
    // Chunked, so that the server compresses each piece as it goes out.
    res.status = 200;
    res.set_chunked_content_provider(file->type, [file, buffer, read_at](std::size_t offset, http::DataSink& sink) {
      if (offset >= file->size) {
        sink.done();
        return true;
      }
      const ssize_t n = read_at(offset, static_cast<std::size_t>(file->size - offset));
      if (n <= 0) return false;  // the file shrank: cut the response
      return sink.write(buffer->data(), static_cast<std::size_t>(n));
    });
    return;
  }
  const std::uint64_t first = whole ? 0 : range.first;
  const std::uint64_t length = whole ? file->size : range.last - range.first + 1;
  if (!whole) {
    res.status = 206;
    res.set_header("Content-Range", "bytes " + std::to_string(range.first) + "-" + std::to_string(range.last) + "/" +
                                        std::to_string(file->size));
  } else {
    res.status = 200;
  }
  res.set_content_provider(static_cast<std::size_t>(length), file->type,
                           [first, buffer, read_at](std::size_t offset, std::size_t want, http::DataSink& sink) {
                             const ssize_t n = read_at(first + offset, want);
                             if (n <= 0) return false;
                             return sink.write(buffer->data(), static_cast<std::size_t>(n));
                           });
}

}  // namespace vigil::server
