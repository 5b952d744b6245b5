// ReportCache: the analyses vigild has computed, kept least recently used
// first out, within a budget of bytes (--report-cache-bytes).
//
// Why a byte budget: the key holds the caller's values (bootstrap, seed,
// unit, aggregate), so a map keyed by them grows with every distinct
// request (5,000 distinct seeds once held 215 MB for good). Counting
// entries would not bound it either: one report of a large sweep is a
// hundred times one of a small sweep. Each entry is charged the bytes of
// its text plus a fixed overhead for the node; an entry larger than the
// whole budget is not kept at all (it is still returned to its caller).
//
// Not thread-safe: ServerState guards it with its own mutex.
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <map>
#include <string>
#include <tuple>

#include "core/analysis.h"

namespace vigil::server {

struct AnalysisReportText {
  std::int64_t trials = 0;
  std::string json, table;
};

class ReportCache {
 public:
  // (sweep, bootstrap, seed, unit, aggregate)
  using Key = std::tuple<std::int64_t, int, std::uint64_t, AnalysisUnit, Aggregate>;
  struct Entry {
    std::int64_t done = -1;        // the sweep's stored results when it was computed
    std::int64_t computed_ms = 0;  // when
    AnalysisReportText report;
  };
  // What an entry is charged beyond its text: the list and map nodes.
  static constexpr std::size_t kEntryOverhead = 256;

  explicit ReportCache(std::size_t budget_bytes) : budget_(budget_bytes) {}

  // The entry, made the most recently used; nullptr if absent.
  const Entry* Find(const Key& key);
  // Stores (or replaces) the entry, then drops the least recently used
  // ones until the total is within the budget.
  void Put(const Key& key, Entry entry);

  std::size_t bytes() const { return bytes_; }
  std::size_t size() const { return index_.size(); }
  std::size_t budget() const { return budget_; }
  static std::size_t Cost(const Entry& e) { return kEntryOverhead + e.report.json.size() + e.report.table.size(); }

 private:
  using List = std::list<std::pair<Key, Entry>>;  // most recently used first
  void Erase(List::iterator it);

  std::size_t budget_;
  std::size_t bytes_ = 0;
  List lru_;
  std::map<Key, List::iterator> index_;
};

}  // namespace vigil::server
