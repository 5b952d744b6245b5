// TrialTableView: a sweep's trial table as the web page pages through it —
// every trial in any state, with its parameters (decoded from the sweep's
// plan) and its outcome (from the store) — sorted and filtered on any
// column on the server, so that no browser ever holds a sweep's 87,480 rows.
//
// A query costs O(rows): filter, then nth_element twice to cut the page out
// and a sort of the page alone, so the thousandth page costs what the first
// does. The rows themselves are built once per sweep and kept by
// TrialTableCache until the sweep's counts change (at most once a second
// while it runs), within --table-cache-bytes.
//
// A sweep of more than kBuiltTrials trials is never built whole (10^7 rows
// would be 2.4 GB): its table is the rows of the trials leased so far (the
// head, 0..next_idx-1, built when at most kBuiltTrials) and a tail of
// never-leased trials, all queued with no worker and no outcome, whose rows
// are made for the page alone from the plan and a store read of the page's
// window. Every column of the tail but the parameters is one value, so a
// filter on index, state, an outcome, worker or attempts, and an order by
// any of those, is served in O(head + page); a filter or order on a
// parameter column is refused (InvalidArgument naming the parameter) while
// the tail is not empty. A head too long to build leaves index order, and
// filters on index, as what is served.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/analysis.h"
#include "core/status.h"
#include "db/experiment_store.h"

namespace vigil::server {

class ServerState;

enum class TableColumn {
  kIndex, kState, kMap, kN, kK, kAlgorithm, kCommRange, kPm, kSource, kRepeat, kSeed,
  kDistribution, kIdleness, kTtf, kFound, kWorker, kAttempts, kRoles, kRoleSwitches,
};
// The names, in the order above: "index", "state", ..., "attempts".
const std::vector<std::string>& TableColumnNames();

struct TableRow {
  std::int64_t index = 0;
  TrialPhase state = TrialPhase::kQueued;
  std::string map;
  int n = 0, k = 0;
  std::string algorithm;
  double comm_range = 0;        // metres; +inf for "global"
  std::string comm_range_text;  // as the trial table writes it
  bool pm = false;
  std::string source;
  int repeat = 0;
  std::uint64_t seed = 0;
  Distribution distribution = Distribution::kAllPatrol;
  bool done = false;  // the outcomes below hold the result
  double idleness = 0, ttf = 0;
  bool found = false;
  std::string worker;  // the holder's or finisher's name; "" for none
  int attempts = 0;
  std::string roles;      // the role policy (a parameter)
  int role_switches = 0;  // an outcome, like idleness
};

struct FilterTerm {
  enum class Op { kEq, kNe, kLt, kLe, kGt, kGe, kContains };
  TableColumn column;
  Op op;
  std::string text;   // the value as given
  double number = 0;  // numeric and boolean columns (true = 1)
  std::uint64_t seed = 0;  // the seed column, exactly (a double holds 2^53)
};

struct TableQuery {
  TableColumn order = TableColumn::kIndex;
  bool descending = false;
  std::vector<FilterTerm> filter;
};

// Parses `order_by` ("ttf", "ttf desc", "ttf asc") and `filter` (terms
// "COL OP VALUE" separated by ';', OP one of = != < <= > >= ~). Errors are
// InvalidArgument naming the parameter and the term ("filter: 'ttf>x': 'x'
// is not a number").
Result<TableQuery> ParseTableQuery(const std::string& order_by, const std::string& filter);

// The rows matching q.filter, in q's order (ties and nulls: by index; rows
// without an outcome sort after those with one when ordering by an outcome,
// either way), from `offset`, at most `limit` of them; `total` matches.
struct TablePage {
  std::int64_t total = 0;
  std::vector<const TableRow*> rows;
};
TablePage QueryTable(const std::vector<TableRow>& rows, const TableQuery& q, std::int64_t offset, int limit);

// Sweeps of at most this many trials are built whole.
inline constexpr std::int64_t kBuiltTrials = 100'000;

// A sweep's table as TrialTableCache keeps it (see the file comment).
struct TableSnapshot {
  std::int64_t total = 0;      // trials in the sweep
  std::vector<TableRow> head;  // trials 0..head.size()-1
  // Trials head.size()..total-1 are all queued, never leased, when true;
  // when false (a head too long to build) they are in any state.
  bool tail_queued = true;
  std::size_t bytes = 0;  // what the snapshot holds, about
};

// The rows of trials first..end-1, in index order, read for a page.
using TailRows = std::function<Result<std::vector<TableRow>>(std::int64_t first, std::int64_t end)>;

struct SnapshotPage {
  std::int64_t total = 0;
  std::vector<TableRow> rows;
};
// QueryTable over a snapshot: the same order and matches as over all of the
// sweep's rows built, or InvalidArgument naming order_by or filter for what
// the tail cannot serve. `sweep` names the sweep in that error.
Result<SnapshotPage> QueryTable(const TableSnapshot& t, const TableQuery& q, std::int64_t offset, int limit,
                                const TailRows& tail, std::int64_t sweep);

// The rows matching a query grouped by one or more columns: per distinct
// combination of their values (as the page shows them), the trials, how
// many are done and found, and the medians of the done trials' raw
// idleness and TTF (steps; 0 when none is done). Groups come in the order
// of their values (numbers by value, text by text). At most kMaxGroups
// groups are returned; `more` says there were others.
struct TableGroup {
  std::vector<std::string> values;  // one per grouped column, in their order
  std::int64_t trials = 0, done = 0, found = 0;
  double median_idleness = 0, median_ttf = 0;
};
struct GroupedTable {
  std::vector<TableColumn> columns;
  std::int64_t total = 0;  // rows matching the filter
  std::vector<TableGroup> groups;
  bool more = false;
};
inline constexpr std::size_t kMaxGroups = 2000;

// Parses `group_by` ("algorithm" or "pm,algorithm,distribution"): at most
// four distinct columns, not index or seed; InvalidArgument naming group_by.
Result<std::vector<TableColumn>> ParseGroupBy(const std::string& group_by);
GroupedTable GroupTable(const std::vector<TableRow>& rows, const TableQuery& q, const std::vector<TableColumn>& by);
// Over a snapshot: InvalidArgument naming group_by while it has a tail (a
// sweep of more than kBuiltTrials trials not all leased).
Result<GroupedTable> GroupTable(const TableSnapshot& t, const TableQuery& q, const std::vector<TableColumn>& by,
                                std::int64_t sweep);
nlohmann::json GroupedTableToJson(const GroupedTable& g);

// The bytes `rows` hold, strings included (TrialTableCache's measure).
std::size_t TableBytes(const std::vector<TableRow>& rows);

nlohmann::json TableRowToJson(const TableRow& r);

// The tables of recently viewed sweeps, rebuilt when a sweep's trial counts
// change, and then at most once a second. Holds at most kSweeps sweeps and
// at most --table-cache-bytes of them (least recently used dropped first;
// a table larger than that serves its page and is not kept).
class TrialTableCache {
 public:
  static constexpr std::size_t kSweeps = 4;
  Result<std::shared_ptr<const TableSnapshot>> Get(ServerState& s, std::int64_t sweep_id);
  // The rows of trials first..end-1 of the sweep, from its plan and the store.
  static Result<std::vector<TableRow>> ReadRows(ServerState& s, std::int64_t sweep_id, std::int64_t first,
                                                std::int64_t end);
  // The bytes the cache holds now.
  std::size_t Bytes();

 private:
  struct Entry {
    std::int64_t version = -1;  // done + failed + leased counts, folded
    std::int64_t built_ms = 0, used_ms = 0;
    std::shared_ptr<const TableSnapshot> table;
  };
  std::mutex mu_;
  std::map<std::int64_t, Entry> entries_;
};

}  // namespace vigil::server
