#include "server/trial_table_view.h"

#include <algorithm>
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
    case C::kWorker: return Kind::kText;
    case C::kPm:
    case C::kFound: return Kind::kBool;
    default: return Kind::kNumber;
  }
}

bool IsOutcome(C c) { return c == C::kIdleness || c == C::kTtf || c == C::kFound; }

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
      "distribution", "idleness", "ttf", "found", "worker", "attempts"};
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

TablePage QueryTable(const std::vector<TableRow>& rows, const TableQuery& q, std::int64_t offset, int limit) {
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
  TablePage page;
  page.total = static_cast<std::int64_t>(match.size());
  const std::size_t from = static_cast<std::size_t>(std::clamp<std::int64_t>(offset, 0, page.total));
  const std::size_t to = std::min(match.size(), from + static_cast<std::size_t>(std::max(limit, 0)));
  if (from >= to) return page;

  // Rows without the outcome being ordered by go last, in index order
  // (rows are in index order already).
  const C c = q.order;
  const double sign = q.descending ? -1 : 1;
  std::vector<SortKey> keys;
  std::vector<const TableRow*> last;
  keys.reserve(match.size());
  std::map<std::string_view, double> ranks;  // a text column's values, then their ranks
  if (KindOf(c) == Kind::kText) {
    for (const TableRow* r : match) ranks.emplace(TextOf(*r, c), 0);
    double rank = 0;
    for (auto& [text, value] : ranks) value = rank++;
  }
  for (const TableRow* r : match) {
    if (IsOutcome(c) && !r->done) {
      last.push_back(r);
      continue;
    }
    SortKey k{0, 0, r->index, r};
    if (KindOf(c) == Kind::kText) {
      k.key = sign * ranks.at(TextOf(*r, c));
    } else if (c == C::kSeed) {
      k.seed_key = q.descending ? ~r->seed : r->seed;
    } else {
      k.key = sign * NumberOf(*r, c);
    }
    keys.push_back(k);
  }
  // Everything before `from` sorts before the page, everything after `to`
  // after it: two selections and a sort of the page alone.
  const std::size_t sorted_to = std::min(to, keys.size());
  if (from < sorted_to) {
    if (from > 0) std::nth_element(keys.begin(), keys.begin() + from, keys.end());
    if (sorted_to < keys.size()) std::nth_element(keys.begin() + from, keys.begin() + sorted_to, keys.end());
    std::sort(keys.begin() + from, keys.begin() + sorted_to);
    for (std::size_t i = from; i < sorted_to; ++i) page.rows.push_back(keys[i].row);
  }
  for (std::size_t i = std::max(from, keys.size()); i < to; ++i) page.rows.push_back(last[i - keys.size()]);
  return page;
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
          {"attempts", r.attempts}};
}

}  // namespace vigil::server
