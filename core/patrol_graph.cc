#include "core/patrol_graph.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>

namespace vigil {
namespace {

struct Token {
  std::string_view text;
  int line = 0;
};

std::vector<Token> Tokenize(std::string_view s) {
  std::vector<Token> out;
  int line = 1;
  std::size_t i = 0;
  while (i < s.size()) {
    if (s[i] == '\n') {
      ++line;
      ++i;
    } else if (std::isspace(static_cast<unsigned char>(s[i]))) {
      ++i;
    } else {
      std::size_t j = i;
      while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
      out.push_back({s.substr(i, j - i), line});
      i = j;
    }
  }
  return out;
}

constexpr std::array<std::string_view, 8> kDirections = {"N", "NE", "E", "SE",
                                                         "S", "SW", "W", "NW"};

class Reader {
 public:
  Reader(const std::vector<Token>& t, const std::string& source) : t_(t), source_(source) {}

  Status Int(const char* what, long long& out) {
    if (i_ >= t_.size()) return Eof(what);
    const Token& tok = t_[i_++];
    auto [p, ec] = std::from_chars(tok.text.data(), tok.text.data() + tok.text.size(), out);
    if (ec != std::errc() || p != tok.text.data() + tok.text.size()) {
      return Bad(tok, what, "an integer");
    }
    return Status::Ok();
  }
  Status Real(const char* what, double& out) {
    if (i_ >= t_.size()) return Eof(what);
    const Token& tok = t_[i_++];
    auto [p, ec] = std::from_chars(tok.text.data(), tok.text.data() + tok.text.size(), out);
    if (ec != std::errc() || p != tok.text.data() + tok.text.size() || !std::isfinite(out)) {
      return Bad(tok, what, "a number");
    }
    return Status::Ok();
  }
  Status Word(const char* what, std::string_view& out) {
    if (i_ >= t_.size()) return Eof(what);
    out = t_[i_++].text;
    return Status::Ok();
  }
  int line() const { return i_ < t_.size() ? t_[i_].line : (t_.empty() ? 1 : t_.back().line); }
  int last_line() const { return i_ == 0 ? 1 : t_[i_ - 1].line; }
  bool at_end() const { return i_ >= t_.size(); }
  const Token& peek() const { return t_[i_]; }
  Status Error(int line, const std::string& msg) const {
    return Status::InvalidArgument(source_ + ":" + std::to_string(line) + ": " + msg);
  }

 private:
  Status Eof(const char* what) const {
    return Error(last_line(), std::string("unexpected end of file: expected ") + what);
  }
  Status Bad(const Token& tok, const char* what, const char* kind) const {
    return Error(tok.line, std::string("bad ") + what + " '" +
                               std::string(tok.text.substr(0, 32)) + "': expected " + kind);
  }

  const std::vector<Token>& t_;
  const std::string& source_;
  std::size_t i_ = 0;
};

#define VIGIL_TRY(expr)              \
  do {                               \
    Status _s = (expr);              \
    if (!_s.ok()) return _s;         \
  } while (0)

}  // namespace

int PatrolGraph::edge_cost_px(int a, int b) const {
  for (const PatrolEdge& e : nodes[a].edges) {
    if (e.to == b) return e.cost_px;
  }
  return -1;
}

Result<PatrolGraph> ParsePatrolGraph(std::string_view text, const std::string& source,
                                     Point origin) {
  const std::vector<Token> tokens = Tokenize(text);
  Reader r(tokens, source);
  PatrolGraph g;
  long long count = 0, w = 0, h = 0;
  VIGIL_TRY(r.Int("vertex count", count));
  if (count <= 0 || count > 100000) return r.Error(r.last_line(), "vertex count must be between 1 and 100000");
  VIGIL_TRY(r.Int("image width", w));
  VIGIL_TRY(r.Int("image height", h));
  if (w <= 0 || h <= 0) return r.Error(r.last_line(), "image width and height must be positive");
  VIGIL_TRY(r.Real("resolution", g.resolution));
  if (g.resolution <= 0) return r.Error(r.last_line(), "resolution must be positive");
  VIGIL_TRY(r.Real("offset x", g.offset.x));
  VIGIL_TRY(r.Real("offset y", g.offset.y));
  g.image_width = static_cast<int>(w);
  g.image_height = static_cast<int>(h);
  g.nodes.resize(count);

  struct RawEdge {
    long long to;
    int line;
  };
  std::vector<std::vector<RawEdge>> raw(count);
  std::vector<bool> seen(count, false);

  for (long long v = 0; v < count; ++v) {
    long long id = 0, x = 0, y = 0, n = 0;
    VIGIL_TRY(r.Int("vertex id", id));
    const int line = r.last_line();
    if (id < 0 || id >= count) {
      return r.Error(line, "vertex id " + std::to_string(id) + " outside 0.." + std::to_string(count - 1));
    }
    if (seen[id]) return r.Error(line, "vertex id " + std::to_string(id) + " appears twice");
    seen[id] = true;
    const std::string node = "node " + std::to_string(id) + ": ";
    VIGIL_TRY(r.Int("x pixel", x));
    VIGIL_TRY(r.Int("y pixel", y));
    VIGIL_TRY(r.Int("neighbour count", n));
    if (n < 0 || n > 8 * count) {  // repeats allowed (merged below), nonsense not
      return r.Error(r.last_line(), node + "neighbour count " + std::to_string(n) + " is impossible");
    }
    PatrolNode& pn = g.nodes[id];
    pn.id = static_cast<int>(id);
    pn.line = line;
    pn.cell = {static_cast<int>(std::clamp<long long>(x, -1, w)), static_cast<int>(std::clamp<long long>(y, -1, h))};
    if (x < 0 || y < 0 || x >= w || y >= h) {
      return r.Error(line, node + "pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                               ") lies outside the " + std::to_string(w) + " x " +
                               std::to_string(h) + " image");
    }
    pn.position = {origin.x + g.offset.x + (x + 0.5) * g.resolution,
                   origin.y + g.offset.y + (y + 0.5) * g.resolution};
    for (long long k = 0; k < n; ++k) {
      long long to = 0, cost = 0;
      std::string_view dir;
      VIGIL_TRY(r.Int("neighbour id", to));
      const int eline = r.last_line();
      VIGIL_TRY(r.Word("direction word", dir));
      if (std::find(kDirections.begin(), kDirections.end(), dir) == kDirections.end()) {
        return r.Error(r.last_line(), node + "unknown direction '" + std::string(dir.substr(0, 8)) +
                                          "' (expected one of N NE E SE S SW W NW)");
      }
      VIGIL_TRY(r.Int("edge cost", cost));
      if (cost < 0) return r.Error(r.last_line(), node + "edge cost must not be negative");
      if (to < 0 || to >= count) {
        return r.Error(eline, node + "edge to node " + std::to_string(to) +
                                  ", which does not exist (ids are 0.." + std::to_string(count - 1) + ")");
      }
      if (to == id) return r.Error(eline, node + "edge to itself");
      // patrolling_sim's own example.graph lists one edge twice (with two
      // different direction words): a repeat at the same cost is the same
      // edge, noted and merged; a repeat at another cost is a contradiction.
      bool repeat = false;
      for (const PatrolEdge& e : pn.edges) {
        if (e.to != to) continue;
        if (e.cost_px != cost) {
          return r.Error(eline, node + "edge to node " + std::to_string(to) +
                                    " listed twice, with costs " + std::to_string(e.cost_px) +
                                    " and " + std::to_string(cost));
        }
        repeat = true;
      }
      if (repeat) {
        g.warnings.push_back(source + ":" + std::to_string(eline) + ": " + node + "edge to node " +
                             std::to_string(to) + " listed twice; counted once");
        continue;
      }
      pn.edges.push_back({static_cast<int>(to), static_cast<int>(cost), cost * g.resolution, std::string(dir)});
      raw[id].push_back({to, eline});
    }
  }
  if (!r.at_end()) {
    return r.Error(r.peek().line, "unexpected '" + std::string(r.peek().text.substr(0, 16)) +
                                      "' after the last of " + std::to_string(count) + " vertices");
  }
  for (int a = 0; a < g.size(); ++a) {
    for (std::size_t k = 0; k < g.nodes[a].edges.size(); ++k) {
      const PatrolEdge& e = g.nodes[a].edges[k];
      const int back = g.edge_cost_px(e.to, a);
      const std::string edge = "edge " + std::to_string(a) + " -> " + std::to_string(e.to);
      if (back < 0) {
        return r.Error(raw[a][k].line, edge + " has no matching edge " + std::to_string(e.to) +
                                           " -> " + std::to_string(a) + " (the patrol graph is undirected)");
      }
      if (back != e.cost_px) {
        return r.Error(raw[a][k].line, edge + " costs " + std::to_string(e.cost_px) + " but " +
                                           std::to_string(e.to) + " -> " + std::to_string(a) +
                                           " costs " + std::to_string(back));
      }
    }
  }
  return g;
}

}  // namespace vigil
