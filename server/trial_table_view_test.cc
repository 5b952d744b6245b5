#include "server/trial_table_view.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace vigil::server {
namespace {

std::vector<TableRow> Rows(int count) {
  std::vector<TableRow> rows;
  for (int i = 0; i < count; ++i) {
    TableRow r;
    r.index = i;
    r.algorithm = i % 3 == 0 ? "pso" : i % 3 == 1 ? "ecoli" : "hcpso";
    r.n = 12;
    r.k = i % 13;
    r.distribution = DistributionOf(r.k, r.n);
    r.comm_range = i % 4 == 3 ? INFINITY : 1.5 * (i % 4 + 1);
    r.seed = 0xFFFFFFFFFFFFFF00ull + static_cast<std::uint64_t>(i);  // beyond a double's integers
    r.done = i % 5 != 4;  // every fifth not done yet
    r.state = r.done ? TrialPhase::kDone : TrialPhase::kQueued;
    r.ttf = (i * 37) % 101;  // many ties
    r.found = r.ttf < 50;
    r.roles = i % 2 ? "give-up" : "static";
    r.role_switches = i % 2 ? i % 7 : 0;
    rows.push_back(r);
  }
  return rows;
}

std::vector<std::int64_t> Indices(const TablePage& p) {
  std::vector<std::int64_t> v;
  for (const TableRow* r : p.rows) v.push_back(r->index);
  return v;
}

TEST(TableQueryTest, ParsesOrderAndFilter) {
  auto q = ParseTableQuery("ttf desc", "algorithm=hcpso; ttf>=10 ;found=true;distribution~Skew;comm_range=global");
  ASSERT_TRUE(q.ok()) << q.status().message();
  EXPECT_EQ(q->order, TableColumn::kTtf);
  EXPECT_TRUE(q->descending);
  ASSERT_EQ(q->filter.size(), 5u);
  EXPECT_EQ(q->filter[1].op, FilterTerm::Op::kGe);
  EXPECT_EQ(q->filter[1].number, 10);
  EXPECT_EQ(q->filter[3].op, FilterTerm::Op::kContains);
  EXPECT_TRUE(std::isinf(q->filter[4].number));
  EXPECT_TRUE(ParseTableQuery("", "").ok());
  EXPECT_TRUE(ParseTableQuery("index asc", ";;").ok());
}

TEST(TableQueryTest, BadInputNamesTheParameterAndTerm) {
  struct Case {
    const char *order, *filter, *message;
  } cases[] = {
      {"nope", "", "order_by: 'nope' is not a column"},
      {"ttf sideways", "", "order_by: 'sideways' is not asc or desc"},
      {"", "ttf>x", "filter: 'ttf>x': 'x' is not a number"},
      {"", "colour=red", "filter: 'colour=red': 'colour' is not a column"},
      {"", "ttf", "filter: 'ttf' is not COLUMN OP VALUE"},
      {"", "found=yes", "filter: 'found=yes': 'yes' is not true or false"},
      {"", "found>true", "found takes = or != only"},
      {"", "ttf~3", "'~' (contains) is for text columns"},
      {"", "seed=-4", "'-4' is not an unsigned 64-bit integer"},
  };
  for (const Case& c : cases) {
    auto q = ParseTableQuery(c.order, c.filter);
    ASSERT_FALSE(q.ok()) << c.filter;
    EXPECT_NE(q.status().message().find(c.message), std::string::npos) << q.status().message();
  }
}

TEST(TableQueryTest, PagesCutFromTheFullOrder) {
  const std::vector<TableRow> rows = Rows(500);
  auto q = ParseTableQuery("ttf desc", "");
  ASSERT_TRUE(q.ok());
  // The whole order in one page, then the same order in pages of 37.
  const TablePage all = QueryTable(rows, q.value(), 0, 1000);
  ASSERT_EQ(all.total, 500);
  ASSERT_EQ(all.rows.size(), 500u);
  std::vector<std::int64_t> paged;
  for (std::int64_t off = 0; off < 500; off += 37) {
    const TablePage p = QueryTable(rows, q.value(), off, 37);
    EXPECT_EQ(p.total, 500);
    for (std::int64_t i : Indices(p)) paged.push_back(i);
  }
  EXPECT_EQ(paged, Indices(all));
  // Descending ttf, ties by index; rows without an outcome last.
  for (std::size_t i = 1; i < all.rows.size(); ++i) {
    const TableRow &a = *all.rows[i - 1], &b = *all.rows[i];
    if (a.done && b.done) {
      EXPECT_TRUE(a.ttf > b.ttf || (a.ttf == b.ttf && a.index < b.index)) << i;
    } else {
      EXPECT_FALSE(!a.done && b.done) << "a row without an outcome before one with";
    }
  }
  EXPECT_FALSE(all.rows.back()->done);
  // Past the end: the total, no rows.
  EXPECT_TRUE(QueryTable(rows, q.value(), 900, 10).rows.empty());
}

// Seeds order exactly too, beyond a double's 2^53, with < <= > >=.
TEST(TableQueryTest, SeedBoundsCompareExactly) {
  const std::vector<TableRow> rows = Rows(10);
  // A bound kept as a double would round up to 2^64 and cast back:
  // undefined behaviour (fuzz/corpus/rest_request/crash-seed-bound).
  auto below = ParseTableQuery("", "seed<" + std::to_string(rows[2].seed));
  ASSERT_TRUE(below.ok());
  EXPECT_EQ(Indices(QueryTable(rows, below.value(), 0, 10)), (std::vector<std::int64_t>{0, 1}));
  auto at_least = ParseTableQuery("", "seed>=" + std::to_string(rows[rows.size() - 2].seed));
  ASSERT_TRUE(at_least.ok());
  EXPECT_EQ(QueryTable(rows, at_least.value(), 0, 10).total, 2);
}

TEST(TableQueryTest, FiltersCombine) {
  const std::vector<TableRow> rows = Rows(300);
  auto q = ParseTableQuery("index", "algorithm=hcpso;ttf<50;comm_range!=global");
  ASSERT_TRUE(q.ok());
  const TablePage p = QueryTable(rows, q.value(), 0, 1000);
  std::int64_t expected = 0;
  for (const TableRow& r : rows) {
    expected += r.algorithm == "hcpso" && r.done && r.ttf < 50 && !std::isinf(r.comm_range);
  }
  EXPECT_EQ(p.total, expected);
  EXPECT_GT(p.total, 0);
  for (const TableRow* r : p.rows) {
    EXPECT_EQ(r->algorithm, "hcpso");
    EXPECT_LT(r->ttf, 50);
    EXPECT_TRUE(r->done);
  }
  // Seeds compare exactly, beyond a double's 2^53.
  auto s = ParseTableQuery("", "seed=" + std::to_string(rows[7].seed));
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(Indices(QueryTable(rows, s.value(), 0, 10)), std::vector<std::int64_t>{7});
  auto d = ParseTableQuery("", "distribution~Skew");
  ASSERT_TRUE(d.ok());
  for (const TableRow* r : QueryTable(rows, d.value(), 0, 1000).rows) {
    EXPECT_TRUE(r->distribution == Distribution::kPatrolSkew || r->distribution == Distribution::kSearchSkew);
  }
}

// A sweep's table as a built head and a never-leased tail pages exactly as
// the same rows built whole, for every order and filter the tail serves;
// the others are refused naming the parameter.
TEST(TableQueryTest, AHeadAndANeverLeasedTailPageAsTheWholeTable) {
  std::vector<TableRow> rows = Rows(400);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    rows[i].worker = i % 7 == 0 ? "w" + std::to_string(i % 3) : "";
    rows[i].attempts = i % 4;
    if (rows[i].state == TrialPhase::kQueued) rows[i].attempts = 0, rows[i].worker.clear();
    if (i % 11 == 5) rows[i].state = TrialPhase::kLeased, rows[i].done = false;
  }
  for (std::size_t i = 250; i < rows.size(); ++i) {  // the tail: never leased
    rows[i].state = TrialPhase::kQueued;
    rows[i].done = false;
    rows[i].worker.clear();
    rows[i].attempts = 0;
  }
  TableSnapshot t;
  t.total = static_cast<std::int64_t>(rows.size());
  t.head.assign(rows.begin(), rows.begin() + 250);
  int reads = 0;
  const TailRows tail = [&](std::int64_t first, std::int64_t end) -> Result<std::vector<TableRow>> {
    ++reads;
    EXPECT_GE(first, 250);
    EXPECT_LE(end - first, 60);  // the page's window, never the whole tail
    return std::vector<TableRow>(rows.begin() + first, rows.begin() + end);
  };
  const char* orders[] = {"", "index desc", "ttf", "ttf desc", "idleness", "found desc", "state", "state desc",
                          "worker", "worker desc", "attempts", "attempts desc", "role_switches desc"};
  const char* filters[] = {"", "state=queued", "state!=done", "state>leased", "found=true", "ttf<40", "role_switches>=2",
                           "attempts<=1", "worker=", "worker~w", "index>=100;index<330", "index!=260;index>245",
                           "index=300", "index=2.5", "index<-3", "index>1e300"};
  for (const char* order : orders) {
    for (const char* filter : filters) {
      auto q = ParseTableQuery(order, filter);
      ASSERT_TRUE(q.ok()) << order << " / " << filter;
      for (std::int64_t offset : {0, 13, 140, 245, 390}) {
        const TablePage want = QueryTable(rows, q.value(), offset, 40);
        auto got = QueryTable(t, q.value(), offset, 40, tail, 9);
        ASSERT_TRUE(got.ok()) << got.status().message();
        EXPECT_EQ(got->total, want.total) << order << " / " << filter << " @" << offset;
        std::vector<std::int64_t> got_indices;
        for (const TableRow& r : got->rows) got_indices.push_back(r.index);
        EXPECT_EQ(got_indices, Indices(want)) << order << " / " << filter << " @" << offset;
      }
    }
  }
  EXPECT_GT(reads, 0);
  for (const auto& [order, filter, field] : {std::tuple{"n", "", "order_by: 'n': sweep 9 has 400 trials"},
                                             std::tuple{"", "algorithm=pso", "filter: 'algorithm': sweep 9"},
                                             std::tuple{"seed desc", "", "order_by: 'seed'"}}) {
    auto q = ParseTableQuery(order, filter);
    ASSERT_TRUE(q.ok());
    auto got = QueryTable(t, q.value(), 0, 10, tail, 9);
    ASSERT_FALSE(got.ok());
    EXPECT_EQ(got.status().code(), Status::Code::kInvalidArgument);
    EXPECT_NE(got.status().message().find(field), std::string::npos) << got.status().message();
  }
  // With no tail every column is served, as over the whole table.
  t.head = rows;
  auto q = ParseTableQuery("seed desc", "algorithm=pso");
  ASSERT_TRUE(q.ok());
  auto got = QueryTable(t, q.value(), 5, 20, tail, 9);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->total, QueryTable(rows, q.value(), 5, 20).total);
  // A head not built: index order and index filters only.
  t.head.clear();
  t.tail_queued = false;
  auto by_index = ParseTableQuery("index desc", "index<120");
  ASSERT_TRUE(by_index.ok());
  const TailRows all = [&](std::int64_t first, std::int64_t end) -> Result<std::vector<TableRow>> {
    return std::vector<TableRow>(rows.begin() + first, rows.begin() + end);
  };
  got = QueryTable(t, by_index.value(), 0, 5, all, 9);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->total, 120);
  ASSERT_EQ(got->rows.size(), 5u);
  EXPECT_EQ(got->rows[0].index, 119);
  auto by_state = ParseTableQuery("", "state=done");
  ASSERT_TRUE(by_state.ok());
  EXPECT_FALSE(QueryTable(t, by_state.value(), 0, 5, all, 9).ok());
}

TEST(TableQueryTest, RowJsonHasNullOutcomesUntilDone) {
  std::vector<TableRow> rows = Rows(5);
  const auto done = TableRowToJson(rows[0]);
  EXPECT_TRUE(done["ttf"].is_number());
  EXPECT_EQ(done["seed_text"], std::to_string(rows[0].seed));
  const auto queued = TableRowToJson(rows[4]);
  EXPECT_TRUE(queued["ttf"].is_null());
  EXPECT_TRUE(queued["found"].is_null());
  EXPECT_EQ(queued["state"], "queued");
}

// The role policy is a parameter column, its switches an outcome one
// (null until done), both sortable and filterable, roles groupable.
TEST(TableQueryTest, RolesAndRoleSwitchesAreColumns) {
  const std::vector<TableRow> rows = Rows(60);
  const auto& names = TableColumnNames();
  EXPECT_EQ(std::vector<std::string>(names.end() - 2, names.end()),
            (std::vector<std::string>{"roles", "role_switches"}));
  auto q = ParseTableQuery("role_switches desc", "roles=give-up;role_switches>=3");
  ASSERT_TRUE(q.ok()) << q.status().message();
  const TablePage page = QueryTable(rows, q.value(), 0, 100);
  int want = 0;
  for (const TableRow& r : rows) want += r.done && r.roles == "give-up" && r.role_switches >= 3;
  EXPECT_EQ(page.total, want);
  ASSERT_FALSE(page.rows.empty());
  for (std::size_t i = 0; i < page.rows.size(); ++i) {
    EXPECT_EQ(page.rows[i]->roles, "give-up");
    EXPECT_GE(page.rows[i]->role_switches, 3);
    if (i > 0) {
      EXPECT_LE(page.rows[i]->role_switches, page.rows[i - 1]->role_switches);
    }
  }
  const auto done = TableRowToJson(rows[1]);
  EXPECT_EQ(done["roles"], "give-up");
  EXPECT_EQ(done["role_switches"], 1);
  const auto queued = TableRowToJson(rows[4]);
  EXPECT_EQ(queued["roles"], "static");
  EXPECT_TRUE(queued["role_switches"].is_null());
  auto by = ParseGroupBy("roles");
  ASSERT_TRUE(by.ok()) << by.status().message();
  auto all = ParseTableQuery("", "");
  ASSERT_TRUE(all.ok());
  const GroupedTable g = GroupTable(rows, all.value(), by.value());
  ASSERT_EQ(g.groups.size(), 2u);
  EXPECT_EQ(g.groups[0].values, std::vector<std::string>{"give-up"});
  EXPECT_EQ(g.groups[0].trials, 30);
}

TEST(TableGroupTest, CountsAndMediansPerGroupOfTheFilteredRows) {
  const std::vector<TableRow> rows = Rows(300);
  auto q = ParseTableQuery("", "comm_range!=global");
  ASSERT_TRUE(q.ok());
  auto by = ParseGroupBy("algorithm, comm_range");
  ASSERT_TRUE(by.ok()) << by.status().message();
  const GroupedTable g = GroupTable(rows, q.value(), by.value());
  // The groups by hand: each (algorithm, range) of the rows with a finite range.
  std::map<std::pair<std::string, double>, std::vector<const TableRow*>> want;
  std::int64_t total = 0;
  for (const TableRow& r : rows) {
    if (std::isinf(r.comm_range)) continue;
    ++total;
    want[{r.algorithm, r.comm_range}].push_back(&r);
  }
  EXPECT_EQ(g.total, total);
  ASSERT_EQ(g.groups.size(), want.size());
  EXPECT_FALSE(g.more);
  // In value order: algorithm text first, then the range's number.
  std::size_t i = 0;
  for (const auto& [key, members] : want) {
    const TableGroup& x = g.groups[i++];
    ASSERT_EQ(x.values.size(), 2u);
    EXPECT_EQ(x.values[0], key.first);
    EXPECT_EQ(x.trials, static_cast<std::int64_t>(members.size()));
    std::vector<double> ttf;
    std::int64_t found = 0;
    for (const TableRow* r : members) {
      if (!r->done) continue;
      ttf.push_back(r->ttf);
      found += r->found;
    }
    std::sort(ttf.begin(), ttf.end());
    const std::size_t n = ttf.size();
    const double median = n % 2 ? ttf[n / 2] : (ttf[n / 2 - 1] + ttf[n / 2]) / 2;
    EXPECT_EQ(x.done, static_cast<std::int64_t>(n));
    EXPECT_EQ(x.found, found);
    EXPECT_DOUBLE_EQ(x.median_ttf, median) << key.first << " " << key.second;
  }
  const nlohmann::json j = GroupedTableToJson(g);
  EXPECT_EQ(j["group_by"], (nlohmann::json{"algorithm", "comm_range"}));
  EXPECT_EQ(j["groups"].size(), want.size());
}

TEST(TableGroupTest, BadGroupByNamesTheParameter) {
  for (const char* bad : {"", "nope", "seed", "ttf", "algorithm,algorithm", "map,n,k,pm,source"}) {
    auto by = ParseGroupBy(bad);
    ASSERT_FALSE(by.ok()) << bad;
    EXPECT_EQ(by.status().message().rfind("group_by: ", 0), 0u) << by.status().message();
  }
  TableSnapshot t;
  t.total = 10;
  t.head = Rows(4);
  auto q = ParseTableQuery("", "");
  auto g = GroupTable(t, q.value(), ParseGroupBy("state").value(), 9);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("group_by: sweep 9"), std::string::npos);
}

}  // namespace
}  // namespace vigil::server
