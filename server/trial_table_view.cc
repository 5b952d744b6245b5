#include "server/trial_table_view.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <string_view>

#include "core/sweep_spec.h"
#include "core/trial_params.h"
#include "core/trial_table.h"

namespace vigil::server {
namespace {

using C = TableColumn;
using Op = FilterTerm::Op;

enum class Kind { kNumber, kText, kBool };

Kind KindOf(C c) {
  switch (c) {
    case C::kState:
    case C::kMap:
    case C::kAlgorithm:
    case C::kSource:
    case C::kDistribution:
    case C::kWorker:
    case C::kRoles: return Kind::kText;
    case C::kPm:
    case C::kFound: return Kind::kBool;
    default: return Kind::kNumber;
  }
}

bool IsOutcome(C c) { return c == C::kIdleness || c == C::kTtf || c == C::kFound || c == C::kRoleSwitches; }

std::string Trim(std::string s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

bool ColumnOf(const std::string& name, C& out) {
  const auto& names = TableColumnNames();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return false;
  out = static_cast<C>(it - names.begin());
  return true;
}

std::string ColumnList() {
  std::string s;
  for (const std::string& n : TableColumnNames()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// The text a text column compares; the number a numeric or boolean one does.
const std::string& TextOf(const TableRow& r, C c) {
  static const std::string kStates[] = {"queued", "leased", "done", "failed"};
  static const std::string kDistributions[] = {"All Patrol", "Patrol Skew", "50/50", "Search Skew", "All Search"};
  switch (c) {
    case C::kState: return kStates[static_cast<int>(r.state)];
    case C::kMap: return r.map;
    case C::kAlgorithm: return r.algorithm;
    case C::kSource: return r.source;
    case C::kDistribution: return kDistributions[static_cast<int>(r.distribution)];
    case C::kRoles: return r.roles;
    default: return r.worker;
  }
}

double NumberOf(const TableRow& r, C c) {
  switch (c) {
    case C::kIndex: return static_cast<double>(r.index);
    case C::kN: return r.n;
    case C::kK: return r.k;
    case C::kCommRange: return r.comm_range;
    case C::kPm: return r.pm;
    case C::kRepeat: return r.repeat;
    case C::kSeed: return static_cast<double>(r.seed);
    case C::kIdleness: return r.idleness;
    case C::kTtf: return r.ttf;
    case C::kFound: return r.found;
    case C::kAttempts: return r.attempts;
    case C::kRoleSwitches: return r.role_switches;
    default: return 0;
  }
}

bool Matches(const TableRow& r, const FilterTerm& t) {
  if (IsOutcome(t.column) && !r.done) return false;  // no outcome matches nothing
  if (KindOf(t.column) == Kind::kText) {
    const std::string& v = TextOf(r, t.column);
    switch (t.op) {
      case Op::kEq: return v == t.text;
      case Op::kNe: return v != t.text;
      case Op::kContains: return v.find(t.text) != std::string::npos;
      case Op::kLt: return v < t.text;
      case Op::kLe: return v <= t.text;
      case Op::kGt: return v > t.text;
      case Op::kGe: return v >= t.text;
    }
  }
  if (t.column == C::kSeed) {  // exact: seeds exceed a double's integers
    const std::uint64_t v = r.seed, w = t.seed;
    switch (t.op) {
      case Op::kEq: return t.text == std::to_string(v);
      case Op::kNe: return t.text != std::to_string(v);
      case Op::kLt: return v < w;
      case Op::kLe: return v <= w;
      case Op::kGt: return v > w;
      case Op::kGe: return v >= w;
      case Op::kContains: return false;
    }
  }
  const double v = NumberOf(r, t.column);
  switch (t.op) {
    case Op::kEq: return v == t.number;
    case Op::kNe: return v != t.number;
    case Op::kLt: return v < t.number;
    case Op::kLe: return v <= t.number;
    case Op::kGt: return v > t.number;
    case Op::kGe: return v >= t.number;
    case Op::kContains: return false;
  }
  return false;
}

// A row's place in q's order as plain numbers, so that the selections
// compare PODs, not rows: `key` (negated for a descending order), then the
// index (ascending either way). Text columns are ranked by their values'
// order among the rows; seeds, which a double cannot hold exactly, use
// `seed_key` instead.
struct SortKey {
  double key;
  std::uint64_t seed_key;
  std::int64_t index;
  const TableRow* row;
};

bool operator<(const SortKey& a, const SortKey& b) {
  if (a.key != b.key) return a.key < b.key;
  if (a.seed_key != b.seed_key) return a.seed_key < b.seed_key;
  return a.index < b.index;
}

}  // namespace

const std::vector<std::string>& TableColumnNames() {
  static const std::vector<std::string> names = {
      "index", "state", "map", "n", "k", "algorithm", "comm_range", "pm", "source", "repeat", "seed",
      "distribution", "idleness", "ttf", "found", "worker", "attempts", "roles", "role_switches"};
  return names;
}

Result<TableQuery> ParseTableQuery(const std::string& order_by, const std::string& filter) {
  TableQuery q;
  if (!Trim(order_by).empty()) {
    std::string col = Trim(order_by), dir;
    if (const auto sp = col.find(' '); sp != std::string::npos) {
      dir = Trim(col.substr(sp + 1));
      col = col.substr(0, sp);
    }
    if (!ColumnOf(col, q.order)) {
      return Status::InvalidArgument("order_by: '" + col.substr(0, 40) + "' is not a column (" + ColumnList() + ")");
    }
    if (dir == "desc") {
      q.descending = true;
    } else if (!dir.empty() && dir != "asc") {
      return Status::InvalidArgument("order_by: '" + dir.substr(0, 40) + "' is not asc or desc");
    }
  }
  std::size_t start = 0;
  while (start <= filter.size()) {
    const std::size_t end = std::min(filter.find(';', start), filter.size());
    const std::string term = Trim(filter.substr(start, end - start));
    start = end + 1;
    if (term.empty()) continue;
    // Appended, not "'" + ...: g++ 12 warns (-Wrestrict) on that form.
    std::string quoted(1, '\'');
    quoted.append(term, 0, 60).push_back('\'');
    const std::size_t op_at = term.find_first_of("=!<>~");
    if (op_at == std::string::npos || op_at == 0) {
      return Status::InvalidArgument("filter: " + quoted + " is not COLUMN OP VALUE (OP: = != < <= > >= ~)");
    }
    FilterTerm t;
    const std::string col = Trim(term.substr(0, op_at));
    if (!ColumnOf(col, t.column)) {
      return Status::InvalidArgument("filter: " + quoted + ": '" + col.substr(0, 40) + "' is not a column (" +
                                     ColumnList() + ")");
    }
    std::size_t value_at = op_at + 1;
    const char a = term[op_at], b = op_at + 1 < term.size() ? term[op_at + 1] : '\0';
    if (a == '!' && b == '=') {
      t.op = Op::kNe, ++value_at;
    } else if (a == '<' && b == '=') {
      t.op = Op::kLe, ++value_at;
    } else if (a == '>' && b == '=') {
      t.op = Op::kGe, ++value_at;
    } else if (a == '=') {
      t.op = Op::kEq;
    } else if (a == '<') {
      t.op = Op::kLt;
    } else if (a == '>') {
      t.op = Op::kGt;
    } else if (a == '~') {
      t.op = Op::kContains;
    } else {
      return Status::InvalidArgument("filter: " + quoted + ": '" + std::string(1, a) + "' is not an operator");
    }
    t.text = Trim(term.substr(value_at));
    const Kind kind = KindOf(t.column);
    if (t.op == Op::kContains && kind != Kind::kText) {
      return Status::InvalidArgument("filter: " + quoted + ": '~' (contains) is for text columns");
    }
    if (kind == Kind::kBool) {
      if (t.text != "true" && t.text != "false") {
        return Status::InvalidArgument("filter: " + quoted + ": '" + t.text.substr(0, 40) + "' is not true or false");
      }
      if (t.op != Op::kEq && t.op != Op::kNe) {
        return Status::InvalidArgument("filter: " + quoted + ": " + col + " takes = or != only");
      }
      t.number = t.text == "true" ? 1 : 0;
    } else if (kind == Kind::kNumber) {
      if (t.column == C::kCommRange && t.text == "global") {
        t.number = INFINITY;
      } else if (t.column == C::kSeed) {
        std::uint64_t v = 0;
        const auto r = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
        if (t.text.empty() || r.ec != std::errc() || r.ptr != t.text.data() + t.text.size()) {
          return Status::InvalidArgument("filter: " + quoted + ": '" + t.text.substr(0, 40) +
                                         "' is not an unsigned 64-bit integer");
        }
        t.seed = v;
        t.number = static_cast<double>(v);
      } else {
        char* e = nullptr;
        t.number = std::strtod(t.text.c_str(), &e);
        if (t.text.empty() || e != t.text.c_str() + t.text.size() || !std::isfinite(t.number)) {
          return Status::InvalidArgument("filter: " + quoted + ": '" + t.text.substr(0, 40) + "' is not a number");
        }
      }
    }
    q.filter.push_back(std::move(t));
  }
  return q;
}

namespace {

// The trials after the built rows that a query matches: lo..hi-1 but the
// excluded ones (index != terms), all with the same row but for their
// index and parameters.
struct Tail {
  std::int64_t lo = 0, hi = 0;
  std::vector<std::int64_t> excluded;  // ascending, each in lo..hi-1
  std::int64_t size() const { return hi > lo ? hi - lo - static_cast<std::int64_t>(excluded.size()) : 0; }
  // The j-th matching trial counted from the low end (or the high one).
  std::int64_t At(std::int64_t j, bool from_high) const {
    if (!from_high) {
      std::int64_t i = lo + j;
      for (std::int64_t e : excluded) i += e <= i;
      return i;
    }
    std::int64_t i = hi - 1 - j;
    for (auto e = excluded.rbegin(); e != excluded.rend(); ++e) i -= *e >= i;
    return i;
  }
};

// What the tail's rows have in common (all but index and parameters).
TableRow TailRow() {
  TableRow r;
  r.state = TrialPhase::kQueued;
  return r;
}

// One item of a page: a built row, or (row == nullptr) a tail trial.
struct Item {
  const TableRow* row = nullptr;
  std::int64_t index = 0;
};

// The page [offset, offset + limit) of the rows of `rows` matching q, then
// the tail placed where q's order puts it. The tail must be one q can
// place (SnapshotQuery checks).
std::int64_t PlanPage(const std::vector<TableRow>& rows, const TableQuery& q, const Tail& tail, std::int64_t offset,
                      int limit, std::vector<Item>& out) {
  std::vector<const TableRow*> match;
  match.reserve(rows.size());
  for (const TableRow& r : rows) {
    bool ok = true;
    for (const FilterTerm& t : q.filter) {
      if (!Matches(r, t)) {
        ok = false;
        break;
      }
    }
    if (ok) match.push_back(&r);
  }
  const std::int64_t total = static_cast<std::int64_t>(match.size()) + tail.size();
  const std::int64_t from = std::clamp<std::int64_t>(offset, 0, total);
  const std::int64_t to = std::min(total, from + std::max(limit, 0));
  if (from >= to) return total;

  std::int64_t pos = 0;  // where the next part starts in the whole order
  auto window = [&](std::int64_t n, std::int64_t& a, std::int64_t& z) {
    a = std::clamp<std::int64_t>(from - pos, 0, n);
    z = std::clamp<std::int64_t>(to - pos, 0, n);
    pos += n;
    return a < z;
  };
  // Sorted keys: everything before the page's part sorts before it,
  // everything after after it: two selections and a sort of the part alone.
  auto take_keys = [&](std::vector<SortKey>::iterator b, std::vector<SortKey>::iterator e) {
    std::int64_t a = 0, z = 0;
    const std::int64_t n = e - b;
    if (!window(n, a, z)) return;
    if (a > 0) std::nth_element(b, b + a, e);
    if (z < n) std::nth_element(b + a, b + z, e);
    std::sort(b + a, b + z);
    for (auto k = b + a; k != b + z; ++k) out.push_back({k->row, k->index});
  };
  auto take_rows = [&](const std::vector<const TableRow*>& v, bool reversed) {
    std::int64_t a = 0, z = 0;
    const std::int64_t n = static_cast<std::int64_t>(v.size());
    if (!window(n, a, z)) return;
    for (std::int64_t i = a; i < z; ++i) {
      const TableRow* r = v[static_cast<std::size_t>(reversed ? n - 1 - i : i)];
      out.push_back({r, r->index});
    }
  };
  auto take_tail = [&](bool from_high) {
    std::int64_t a = 0, z = 0;
    if (!window(tail.size(), a, z)) return;
    for (std::int64_t i = a; i < z; ++i) out.push_back({nullptr, tail.At(i, from_high)});
  };

  const C c = q.order;
  if (c == C::kIndex) {  // the rows are in index order, and the tail after them
    if (!q.descending) {
      take_rows(match, false);
      take_tail(false);
    } else {
      take_tail(true);
      take_rows(match, true);
    }
    return total;
  }
  // Rows without the outcome being ordered by go last, in index order
  // (rows are in index order already), and the tail (no outcome) after them.
  const double sign = q.descending ? -1 : 1;
  const TableRow tail_row = TailRow();
  std::vector<SortKey> keys;
  std::vector<const TableRow*> last;
  keys.reserve(match.size());
  std::map<std::string_view, double> ranks;  // a text column's values, then their ranks
  if (KindOf(c) == Kind::kText) {
    for (const TableRow* r : match) ranks.emplace(TextOf(*r, c), 0);
    if (tail.size() > 0) ranks.emplace(TextOf(tail_row, c), 0);
    double rank = 0;
    for (auto& [text, value] : ranks) value = rank++;
  }
  auto key_of = [&](const TableRow& r) {
    SortKey k{0, 0, r.index, &r};
    if (KindOf(c) == Kind::kText) {
      k.key = sign * ranks.at(TextOf(r, c));
    } else if (c == C::kSeed) {
      k.seed_key = q.descending ? ~r.seed : r.seed;
    } else {
      k.key = sign * NumberOf(r, c);
    }
    return k;
  };
  for (const TableRow* r : match) {
    if (IsOutcome(c) && !r->done) {
      last.push_back(r);
      continue;
    }
    keys.push_back(key_of(*r));
  }
  if (IsOutcome(c) || tail.size() == 0) {
    take_keys(keys.begin(), keys.end());
    take_rows(last, false);
    take_tail(false);
    return total;
  }
  // A column the tail has one value of: its trials sort together, after
  // the rows with the same value (their indices are lower).
  SortKey at = key_of(tail_row);
  at.index = tail.lo;
  const auto split = std::partition(keys.begin(), keys.end(), [&](const SortKey& k) { return k < at; });
  take_keys(keys.begin(), split);
  take_tail(false);
  take_keys(split, keys.end());
  return total;
}

bool IsParameter(C c) {
  switch (c) {
    case C::kMap:
    case C::kN:
    case C::kK:
    case C::kAlgorithm:
    case C::kCommRange:
    case C::kPm:
    case C::kSource:
    case C::kRepeat:
    case C::kSeed:
    case C::kDistribution:
    case C::kRoles: return true;
    default: return false;
  }
}

// An index as the whole number v rounds to, clamped to -1..limit + 1.
std::int64_t Whole(double v, std::int64_t limit, bool up) {
  const double r = up ? std::ceil(v) : std::floor(v);
  if (!(r > -1)) return -1;
  if (r > static_cast<double>(limit) + 1) return limit + 1;
  return static_cast<std::int64_t>(r);
}

}  // namespace

TablePage QueryTable(const std::vector<TableRow>& rows, const TableQuery& q, std::int64_t offset, int limit) {
  std::vector<Item> items;
  TablePage page;
  page.total = PlanPage(rows, q, Tail{}, offset, limit, items);
  for (const Item& i : items) page.rows.push_back(i.row);
  return page;
}

Result<SnapshotPage> QueryTable(const TableSnapshot& t, const TableQuery& q, std::int64_t offset, int limit,
                                const TailRows& tail_rows, std::int64_t sweep) {
  Tail tail;
  tail.lo = static_cast<std::int64_t>(t.head.size());
  tail.hi = std::max(t.total, tail.lo);
  if (tail.hi > tail.lo) {
    // What can be served over the tail without making its rows.
    const std::string over = "sweep " + std::to_string(sweep) + " has " + std::to_string(t.total) +
                             " trials, more than " + std::to_string(kBuiltTrials) + ", and " +
                             std::to_string(tail.hi - tail.lo) +
                             (t.tail_queued ? " of them not yet leased" : " of them not built") + ": ";
    const std::string served = t.tail_queued ? "index, state, idleness, ttf, found, worker, attempts or role_switches" : "index";
    const std::string& name = TableColumnNames()[static_cast<std::size_t>(q.order)];
    if (q.order != C::kIndex && (IsParameter(q.order) || !t.tail_queued)) {
      return Status::InvalidArgument("order_by: '" + name + "': " + over + "order by " + served);
    }
    const TableRow tail_row = TailRow();
    for (const FilterTerm& f : q.filter) {
      const std::string& col = TableColumnNames()[static_cast<std::size_t>(f.column)];
      if (f.column != C::kIndex && (IsParameter(f.column) || !t.tail_queued)) {
        return Status::InvalidArgument("filter: '" + col + "': " + over + "filter on " + served);
      }
      if (f.column != C::kIndex) {
        if (!Matches(tail_row, f)) tail.hi = tail.lo;
        continue;
      }
      const std::int64_t last = t.total;
      switch (f.op) {
        case Op::kLt: tail.hi = std::min(tail.hi, Whole(f.number, last, true)); break;
        case Op::kLe: tail.hi = std::min(tail.hi, Whole(f.number, last, false) + 1); break;
        case Op::kGt: tail.lo = std::max(tail.lo, Whole(f.number, last, false) + 1); break;
        case Op::kGe: tail.lo = std::max(tail.lo, Whole(f.number, last, true)); break;
        case Op::kEq:
          if (f.number != std::floor(f.number)) {
            tail.hi = tail.lo;
          } else {
            tail.lo = std::max(tail.lo, Whole(f.number, last, true));
            tail.hi = std::min(tail.hi, Whole(f.number, last, true) + 1);
          }
          break;
        case Op::kNe:
          if (f.number == std::floor(f.number) && f.number >= 0 && f.number < static_cast<double>(last)) {
            tail.excluded.push_back(static_cast<std::int64_t>(f.number));
          }
          break;
        case Op::kContains: break;
      }
    }
    std::sort(tail.excluded.begin(), tail.excluded.end());
    tail.excluded.erase(std::unique(tail.excluded.begin(), tail.excluded.end()), tail.excluded.end());
    std::erase_if(tail.excluded, [&](std::int64_t e) { return e < tail.lo || e >= tail.hi; });
  }
  std::vector<Item> items;
  SnapshotPage page;
  page.total = PlanPage(t.head, q, tail, offset, limit, items);
  // The tail's rows of the page, read as one window.
  std::int64_t first = -1, end = -1;
  for (const Item& i : items) {
    if (i.row) continue;
    first = first < 0 ? i.index : std::min(first, i.index);
    end = std::max(end, i.index + 1);
  }
  std::vector<TableRow> read;
  if (first >= 0) {
    auto r = tail_rows(first, end);
    if (!r.ok()) return r.status();
    read = std::move(r.value());
  }
  page.rows.reserve(items.size());
  for (const Item& i : items) {
    if (i.row) {
      page.rows.push_back(*i.row);
      continue;
    }
    const auto it = std::lower_bound(read.begin(), read.end(), i.index,
                                     [](const TableRow& r, std::int64_t v) { return r.index < v; });
    if (it == read.end() || it->index != i.index) {
      return Status::IoError("trial table: trial " + std::to_string(i.index) + " was not read");
    }
    page.rows.push_back(*it);
  }
  return page;
}

namespace {

// A column's value as the table shows it (TableRowToJson's text).
std::string ShownText(const TableRow& r, C c) {
  switch (KindOf(c)) {
    case Kind::kText: return TextOf(r, c);
    case Kind::kBool: return NumberOf(r, c) != 0 ? "true" : "false";
    default: break;
  }
  if (c == C::kCommRange) return r.comm_range_text;
  return std::to_string(static_cast<std::int64_t>(NumberOf(r, c)));
}

double Median(std::vector<double>& v) {
  if (v.empty()) return 0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double hi = v[mid];
  if (v.size() % 2) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return (lo + hi) / 2;
}

}  // namespace

Result<std::vector<TableColumn>> ParseGroupBy(const std::string& group_by) {
  std::vector<TableColumn> by;
  std::size_t start = 0;
  while (start <= group_by.size()) {
    const std::size_t end = std::min(group_by.find(',', start), group_by.size());
    const std::string name = Trim(group_by.substr(start, end - start));
    start = end + 1;
    if (name.empty()) continue;
    C c;
    if (!ColumnOf(name, c)) {
      return Status::InvalidArgument("group_by: '" + name.substr(0, 40) + "' is not a column (" + ColumnList() + ")");
    }
    if (c == C::kIndex || c == C::kSeed || c == C::kIdleness || c == C::kTtf) {
      return Status::InvalidArgument("group_by: '" + name + "' has a value per trial; group by a parameter, state, " +
                                     "found, worker or attempts");
    }
    if (std::find(by.begin(), by.end(), c) != by.end()) {
      return Status::InvalidArgument("group_by: '" + name + "' is named twice");
    }
    by.push_back(c);
  }
  if (by.empty()) return Status::InvalidArgument("group_by: name at least one column");
  if (by.size() > 4) return Status::InvalidArgument("group_by: at most 4 columns");
  return by;
}

GroupedTable GroupTable(const std::vector<TableRow>& rows, const TableQuery& q, const std::vector<TableColumn>& by) {
  GroupedTable out;
  out.columns = by;
  std::vector<const TableRow*> match;
  match.reserve(rows.size());
  for (const TableRow& r : rows) {
    bool ok = true;
    for (const FilterTerm& t : q.filter) {
      if (!Matches(r, t)) {
        ok = false;
        break;
      }
    }
    if (ok) match.push_back(&r);
  }
  out.total = static_cast<std::int64_t>(match.size());
  // Each column's distinct values ranked in their order, so that a group's
  // key is a few small integers (no string per row) and the keys' order
  // is the values' order.
  const std::size_t n = by.size();
  std::vector<std::map<std::string_view, std::uint32_t>> texts(n);
  std::vector<std::map<double, std::uint32_t>> numbers(n);
  for (std::size_t i = 0; i < n; ++i) {
    const bool text = KindOf(by[i]) == Kind::kText;
    for (const TableRow* r : match) {
      if (text) {
        texts[i].emplace(TextOf(*r, by[i]), 0);
      } else {
        numbers[i].emplace(NumberOf(*r, by[i]), 0);
      }
    }
    std::uint32_t rank = 0;
    for (auto& [value, at] : texts[i]) at = rank++;
    for (auto& [value, at] : numbers[i]) at = rank++;
  }
  struct Acc {
    TableGroup g;
    std::vector<double> idleness, ttf;
  };
  using Key = std::array<std::uint32_t, 4>;  // ParseGroupBy allows at most 4 columns
  std::map<Key, Acc> groups;
  for (const TableRow* r : match) {
    Key key{};
    for (std::size_t i = 0; i < n && i < key.size(); ++i) {
      key[i] = KindOf(by[i]) == Kind::kText ? texts[i].at(TextOf(*r, by[i])) : numbers[i].at(NumberOf(*r, by[i]));
    }
    Acc& a = groups[key];
    if (a.g.values.empty()) {
      for (C c : by) a.g.values.push_back(ShownText(*r, c));
    }
    ++a.g.trials;
    if (r->done) {
      ++a.g.done;
      a.g.found += r->found;
      a.idleness.push_back(r->idleness);
      a.ttf.push_back(r->ttf);
    }
  }
  for (auto& [key, a] : groups) {
    if (out.groups.size() >= kMaxGroups) {
      out.more = true;
      break;
    }
    a.g.median_idleness = Median(a.idleness);
    a.g.median_ttf = Median(a.ttf);
    out.groups.push_back(std::move(a.g));
  }
  return out;
}

Result<GroupedTable> GroupTable(const TableSnapshot& t, const TableQuery& q, const std::vector<TableColumn>& by,
                                std::int64_t sweep) {
  if (static_cast<std::int64_t>(t.head.size()) < t.total) {
    return Status::InvalidArgument("group_by: sweep " + std::to_string(sweep) + " has " + std::to_string(t.total) +
                                   " trials, more than " + std::to_string(kBuiltTrials) +
                                   ", not all leased yet: its table cannot be grouped until they are");
  }
  return GroupTable(t.head, q, by);
}

nlohmann::json GroupedTableToJson(const GroupedTable& g) {
  using J = nlohmann::json;
  J cols = J::array(), list = J::array();
  for (C c : g.columns) cols.push_back(TableColumnNames()[static_cast<std::size_t>(c)]);
  for (const TableGroup& x : g.groups) {
    list.push_back({{"values", x.values},
                    {"trials", x.trials},
                    {"done", x.done},
                    {"found", x.found},
                    {"median_idleness", x.done ? J(x.median_idleness) : J(nullptr)},
                    {"median_ttf", x.done ? J(x.median_ttf) : J(nullptr)}});
  }
  return {{"group_by", cols}, {"total_size", g.total}, {"groups", list}, {"more", g.more}};
}

std::size_t TableBytes(const std::vector<TableRow>& rows) {
  std::size_t bytes = rows.capacity() * sizeof(TableRow);
  auto heap = [](const std::string& s) { return s.capacity() > 15 ? s.capacity() + 1 : 0; };
  for (const TableRow& r : rows) {
    bytes += heap(r.map) + heap(r.algorithm) + heap(r.comm_range_text) + heap(r.source) + heap(r.worker) +
             heap(r.roles);
  }
  return bytes;
}

nlohmann::json TableRowToJson(const TableRow& r) {
  using J = nlohmann::json;
  static const char* kStates[] = {"queued", "leased", "done", "failed"};
  return {{"index", r.index},
          {"state", kStates[static_cast<int>(r.state)]},
          {"map", r.map},
          {"n", r.n},
          {"k", r.k},
          {"algorithm", r.algorithm},
          {"comm_range", r.comm_range_text},
          {"pm", r.pm},
          {"source", r.source},
          {"repeat", r.repeat},
          {"seed", r.seed},
          {"seed_text", std::to_string(r.seed)},
          {"distribution", DistributionName(r.distribution)},
          {"idleness", r.done ? J(r.idleness) : J(nullptr)},
          {"ttf", r.done ? J(r.ttf) : J(nullptr)},
          {"found", r.done ? J(r.found) : J(nullptr)},
          {"worker", r.worker.empty() ? J(nullptr) : J(r.worker)},
          {"attempts", r.attempts},
          {"roles", r.roles},
          {"role_switches", r.done ? J(r.role_switches) : J(nullptr)}};
}

}  // namespace vigil::server
