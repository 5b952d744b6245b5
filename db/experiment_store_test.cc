#include "db/experiment_store.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "db/migrations.h"

namespace vigil {
namespace {

namespace fs = std::filesystem;

::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

// A result that encodes its own index, so any stored row can be checked.
TrialRow RowFor(std::int64_t idx, int variant = 0) {
  TrialRow r;
  r.map = "cumberland";
  r.n = 12;
  r.k = static_cast<int>(idx % 13);
  // Built as strings, not assigned from char pointers: GCC 12 warns
  // (-Wrestrict, a known false positive) about the latter once inlined here.
  r.algorithm = std::string(variant == 0 ? "pso" : "ecoli");
  r.comm_range = std::string(idx % 2 == 0 ? "4" : "global");
  r.pm = idx % 3 == 0;
  r.source = "open";
  r.repeat = static_cast<int>(idx);
  r.seed = 0xF000000000000000ULL + static_cast<std::uint64_t>(idx);  // high bit set: survives int64 storage
  r.idleness = 10.25 + static_cast<double>(idx) + variant;
  r.ttf = 100.0 + static_cast<double>(idx);
  r.found = idx % 5 != 0;
  return r;
}

std::string CsvFor(std::int64_t idx, int variant = 0) {
  return "cumberland,12,pso," + std::to_string(idx) + ",v" + std::to_string(variant) + ",\"a,b\"\n";
}

TrialOutcome OutcomeFor(std::int64_t sweep, std::int64_t idx, int variant = 0) {
  return TrialOutcome{sweep, idx, RowFor(idx, variant), CsvFor(idx, variant)};
}

bool SameRow(const TrialRow& a, const TrialRow& b) {
  return a.map == b.map && a.n == b.n && a.k == b.k && a.algorithm == b.algorithm && a.comm_range == b.comm_range &&
         a.pm == b.pm && a.source == b.source && a.repeat == b.repeat && a.seed == b.seed &&
         a.idleness == b.idleness && a.ttf == b.ttf && a.found == b.found;
}

// Direct access to the file, for fault injection and for checks the API
// does not offer.
class RawDb {
 public:
  explicit RawDb(const std::string& path) { sqlite3_open(path.c_str(), &db_); }
  ~RawDb() { sqlite3_close(db_); }
  void Exec(const std::string& sql) {
    char* err = nullptr;
    const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
    EXPECT_EQ(rc, SQLITE_OK) << sql << ": " << (err ? err : "");
    sqlite3_free(err);
  }
  long long Int(const std::string& sql) {
    sqlite3_stmt* st = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sql;
    long long v = -1;
    if (st != nullptr && sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return v;
  }
  std::string Text(const std::string& sql) {
    sqlite3_stmt* st = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sql;
    std::string v;
    if (st != nullptr && sqlite3_step(st) == SQLITE_ROW) {
      const unsigned char* p = sqlite3_column_text(st, 0);
      if (p != nullptr) v = reinterpret_cast<const char*>(p);
    }
    sqlite3_finalize(st);
    return v;
  }
  sqlite3* get() { return db_; }

 private:
  sqlite3* db_ = nullptr;
};

// The sweeps whose kept counts differ from the trials they count ("" when
// all agree), and what breaks the layout of rows and ranges: a row at or
// above next_idx, ranges that overlap or reach past it, a trial below it
// with neither a row nor a range. Every test checks this at its end.
std::string CountMismatches(const std::string& path) {
  RawDb raw(path);
  if (raw.Int("SELECT count(*) FROM sqlite_master WHERE name = 'sweep_counts'") != 1) return "";  // not a vigil file
  const char* kCount = "(SELECT count(*) FROM trials t WHERE t.sweep_id = c.sweep_id AND t.state = '";
  // Trials of ranges without a row: leased.
  const char* kInRanges = "(SELECT coalesce(sum(r.end_idx - r.first_idx - (SELECT count(*) FROM trials t "
                          "  WHERE t.sweep_id = r.sweep_id AND t.idx >= r.first_idx AND t.idx < r.end_idx)), 0) "
                          "FROM lease_ranges r WHERE r.sweep_id = c.sweep_id)";
  const char* kNeverLeased = "(SELECT s.total - s.next_idx FROM sweeps s WHERE s.id = c.sweep_id)";
  const std::string sql = std::string("SELECT group_concat(sweep_id) FROM sweep_counts c WHERE ") + "queued <> " +
                          kCount + "queued') + " + kNeverLeased + " OR leased <> " + kCount + "leased') + " +
                          kInRanges + " OR done <> " + kCount + "done') OR failed <> " + kCount + "failed')";
  std::string bad = raw.Text(sql);
  if (raw.Int("SELECT count(*) FROM sweeps WHERE id NOT IN (SELECT sweep_id FROM sweep_counts)") != 0) {
    bad += " (sweeps without counts)";
  }
  if (raw.Int("SELECT count(*) FROM trials t JOIN sweeps s ON s.id = t.sweep_id WHERE t.idx >= s.next_idx") != 0) {
    bad += " (rows at or above next_idx)";
  }
  if (raw.Int("SELECT count(*) FROM lease_ranges r JOIN sweeps s ON s.id = r.sweep_id "
              "WHERE r.end_idx > s.next_idx") != 0) {
    bad += " (ranges past next_idx)";
  }
  if (raw.Int("SELECT count(*) FROM lease_ranges a JOIN lease_ranges b ON a.sweep_id = b.sweep_id AND a.id < b.id "
              "  AND a.first_idx < b.end_idx AND b.first_idx < a.end_idx") != 0) {
    bad += " (overlapping ranges)";
  }
  // Below next_idx every trial has a row or a range.
  if (raw.Int("SELECT count(*) FROM sweep_counts c JOIN sweeps s ON s.id = c.sweep_id WHERE "
              "  (SELECT count(*) FROM trials t WHERE t.sweep_id = s.id) + " + std::string(kInRanges) +
              "  <> s.next_idx") != 0) {
    bad += " (trials below next_idx with neither a row nor a range)";
  }
  return bad;
}

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("vigil_db_test_" + std::to_string(getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    path_ = (dir_ / "state" / "vigil.db").string();  // the folder does not exist yet: Open creates it
  }
  void TearDown() override {
    if (fs::exists(path_)) {
      EXPECT_EQ(CountMismatches(path_), "") << "kept counts drifted from the trial rows";
    }
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  std::unique_ptr<ExperimentStore> OpenStore() {
    Result<std::unique_ptr<ExperimentStore>> s = ExperimentStore::Open(path_);
    EXPECT_TRUE(s.ok()) << s.status().message();
    return s.ok() ? std::move(s.value()) : nullptr;
  }

  static std::int64_t MustCreate(ExperimentStore& s, std::int64_t total, std::int64_t now = 1000,
                                 const std::string& name = "sweep") {
    Result<std::int64_t> id = s.CreateSweep(name, R"({"name":")" + name + R"("})", total, false, now);
    EXPECT_TRUE(id.ok()) << id.status().message();
    return id.ok() ? id.value() : -1;
  }
  static std::int64_t MustRegister(ExperimentStore& s, const std::string& name, std::int64_t now = 1000) {
    Result<std::int64_t> id = s.RegisterWorker(name, "host-" + name, 2, now);
    EXPECT_TRUE(id.ok()) << id.status().message();
    return id.ok() ? id.value() : -1;
  }
  static std::vector<Lease> MustClaim(ExperimentStore& s, std::int64_t worker, int max, std::int64_t lease_ms,
                                      std::int64_t now) {
    Result<std::vector<Lease>> r = s.Claim(worker, max, lease_ms, now);
    EXPECT_TRUE(r.ok()) << r.status().message();
    return r.ok() ? r.value() : std::vector<Lease>();
  }
  static std::vector<ReportStatus> MustReport(ExperimentStore& s, std::int64_t worker,
                                              const std::vector<TrialOutcome>& o, std::int64_t now) {
    Result<std::vector<ReportStatus>> r = s.Report(worker, o, now);
    EXPECT_TRUE(r.ok()) << r.status().message();
    return r.ok() ? r.value() : std::vector<ReportStatus>();
  }
  static SweepInfo MustGet(ExperimentStore& s, std::int64_t id) {
    Result<SweepInfo> r = s.GetSweep(id);
    EXPECT_TRUE(r.ok()) << r.status().message();
    return r.ok() ? r.value() : SweepInfo();
  }

  fs::path dir_;
  std::string path_;
};

// ---- opening and migrations -------------------------------------------------

TEST_F(StoreTest, MigratesNewFileAndReopensIdempotently) {
  {
    auto store = OpenStore();
    ASSERT_TRUE(store);
    Result<StoreSettings> st = store->Settings();
    ASSERT_TRUE(st.ok()) << st.status().message();
    EXPECT_EQ(st->schema_version, ExperimentStore::LatestSchemaVersion());
    MustCreate(*store, 3);
  }
  EXPECT_TRUE(fs::exists(path_));
  for (int i = 0; i < 2; ++i) {
    auto store = OpenStore();
    ASSERT_TRUE(store);
    Result<std::vector<SweepInfo>> all = store->ListSweeps();
    ASSERT_TRUE(all.ok());
    ASSERT_EQ(all->size(), 1u);
    EXPECT_EQ(all->front().queued, 3);
  }
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM schema_version"), ExperimentStore::LatestSchemaVersion());
  EXPECT_EQ(raw.Int("SELECT max(version) FROM schema_version"), ExperimentStore::LatestSchemaVersion());
}

TEST_F(StoreTest, RefusesDatabaseFromNewerVersion) {
  { ASSERT_TRUE(OpenStore()); }
  const int newer = ExperimentStore::LatestSchemaVersion() + 1;
  {
    RawDb raw(path_);
    raw.Exec("INSERT INTO schema_version (version, applied_ms) VALUES (" + std::to_string(newer) + ", 0)");
  }
  Result<std::unique_ptr<ExperimentStore>> s = ExperimentStore::Open(path_);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(Contains(s.status().message(), path_));
  EXPECT_TRUE(Contains(s.status().message(), "schema version " + std::to_string(newer) + " is newer"));
  EXPECT_TRUE(Contains(s.status().message(), "newer vigild"));
}

TEST_F(StoreTest, RefusesForeignDatabase) {
  fs::create_directories(fs::path(path_).parent_path());
  {
    RawDb raw(path_);
    raw.Exec("CREATE TABLE photos (id INTEGER PRIMARY KEY)");
  }
  Result<std::unique_ptr<ExperimentStore>> s = ExperimentStore::Open(path_);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(Contains(s.status().message(), "not a vigil database"));
}

TEST_F(StoreTest, EachMigrationIsItsOwnTransaction) {
  fs::create_directories(dir_);
  RawDb raw((dir_ / "m.db").string());
  const std::vector<Migration> broken = {{1, "CREATE TABLE a (x)"},
                                         {2, "CREATE TABLE b (x); CREATE TABLE c (x) oops"}};
  Result<int> r = ApplyMigrations(raw.get(), broken, "m.db", 0);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "migration 2: "));
  ASSERT_TRUE(SchemaVersion(raw.get()).ok());
  EXPECT_EQ(SchemaVersion(raw.get()).value(), 1);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE name = 'a'"), 1);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE name = 'b'"), 0);  // rolled back with 2

  const std::vector<Migration> fixed = {{1, "CREATE TABLE a (x)"}, {2, "CREATE TABLE b (x); CREATE TABLE c (x)"}};
  r = ApplyMigrations(raw.get(), fixed, "m.db", 0);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r.value(), 2);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM sqlite_master WHERE name IN ('b', 'c')"), 2);
}

TEST_F(StoreTest, RunsWithWalAndForeignKeys) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  Result<StoreSettings> st = store->Settings();
  ASSERT_TRUE(st.ok()) << st.status().message();
  EXPECT_EQ(st->journal_mode, "wal");
  EXPECT_TRUE(st->foreign_keys);
  EXPECT_EQ(st->synchronous, "normal");
  EXPECT_GT(st->busy_timeout_ms, 0);
  EXPECT_EQ(st->path, path_);
  RawDb raw(path_);  // WAL is a property of the file, visible to any connection
  EXPECT_EQ(raw.Text("PRAGMA journal_mode"), "wal");
}

TEST_F(StoreTest, OpenNamesAFolderItCannotCreate) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "plain-file") << "x";
  Result<std::unique_ptr<ExperimentStore>> s = ExperimentStore::Open((dir_ / "plain-file" / "vigil.db").string());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), Status::Code::kIoError);
  EXPECT_TRUE(Contains(s.status().message(), "cannot create the folder"));
}

// ---- sweeps -----------------------------------------------------------------

TEST_F(StoreTest, CreatesPaperSizedSweep) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const auto t0 = std::chrono::steady_clock::now();
  Result<std::int64_t> id = store->CreateSweep("paper", R"({"name":"paper"})", 87480, true, 5000);
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_TRUE(id.ok()) << id.status().message();
  SweepInfo s = MustGet(*store, id.value());
  const auto t2 = std::chrono::steady_clock::now();
  EXPECT_EQ(s.name, "paper");
  EXPECT_EQ(s.spec_json, "");  // the basic view
  EXPECT_EQ(store->GetSweep(id.value(), SweepView::kWithSpec)->spec_json, R"({"name":"paper"})");
  {
    // No row per trial: they are all queued above next_idx (schema 5).
    RawDb raw(path_);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM trials"), 0);
    EXPECT_EQ(raw.Int("SELECT next_idx FROM sweeps WHERE id = " + std::to_string(id.value())), 0);
  }
  EXPECT_EQ(store->GetTrial(id.value(), 87479)->state, TrialPhase::kQueued);
  EXPECT_EQ(store->GetTrial(id.value(), 87480).status().code(), Status::Code::kNotFound);
  EXPECT_EQ(s.state, SweepState::kQueued);
  EXPECT_EQ(s.total, 87480);
  EXPECT_EQ(s.queued, 87480);
  EXPECT_EQ(s.leased + s.done + s.failed, 0);
  EXPECT_EQ(s.created_ms, 5000);
  EXPECT_EQ(s.finished_ms, 0);
  EXPECT_TRUE(s.record_telemetry);
  using ms = std::chrono::duration<double, std::milli>;
  // Reported, not asserted: budgets are measured by bench/.
  std::cout << "[ info ] CreateSweep(87480): " << ms(t1 - t0).count()
            << " ms; GetSweep counts: " << ms(t2 - t1).count() << " ms\n";
}

TEST_F(StoreTest, FailedCreateSweepStoresNothing) {
  { ASSERT_TRUE(OpenStore()); }
  {
    RawDb raw(path_);
    // The sweep's last insert, after its row and its spec.
    raw.Exec("CREATE TRIGGER fail_midway BEFORE INSERT ON sweep_counts "
             "BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
  }
  auto store = OpenStore();
  ASSERT_TRUE(store);
  Result<std::int64_t> id = store->CreateSweep("doomed", "{}", 10000, false, 1000);
  ASSERT_FALSE(id.ok());
  EXPECT_TRUE(Contains(id.status().message(), "create sweep: "));
  EXPECT_TRUE(Contains(id.status().message(), "injected failure"));
  Result<std::vector<SweepInfo>> all = store->ListSweeps();
  ASSERT_TRUE(all.ok());
  EXPECT_TRUE(all->empty());
  {
    RawDb raw(path_);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM sweeps"), 0);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM sweep_specs"), 0);
    raw.Exec("DROP TRIGGER fail_midway");
  }
  // The store is not left broken: the same call now succeeds.
  const std::int64_t ok = MustCreate(*store, 10000);
  EXPECT_EQ(MustGet(*store, ok).queued, 10000);
}

TEST_F(StoreTest, BigSweepIsStoredAtOnceAndLeasedInRanges) {
  // A sweep's trials have no rows until they are leased in ranges and
  // reported, so a sweep of any size is three rows, stored at once: a row
  // per trial would hold the store for seconds in one transaction.
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const auto t0 = std::chrono::steady_clock::now();
  const std::int64_t big = MustCreate(*store, 9'000'000);
  std::cout << "[ info ] CreateSweep(9,000,000): "
            << std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() << " ms\n";
  const std::int64_t w = MustRegister(*store, "w");
  const std::vector<Lease> got = MustClaim(*store, w, 5000, 1000, 10);
  ASSERT_EQ(got.size(), 5000u);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], (Lease{big, static_cast<std::int64_t>(i), 1}));
  const SweepInfo s = MustGet(*store, big);
  EXPECT_EQ(s.queued, 9'000'000 - 5000);
  EXPECT_EQ(s.leased, 5000);
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM trials"), 0);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM lease_ranges"), 1);
  EXPECT_EQ(raw.Int("SELECT next_idx FROM sweeps WHERE id = " + std::to_string(big)), 5000);
  Result<TrialState> t = store->GetTrial(big, 4999);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kLeased);
  EXPECT_EQ(t->worker_id, w);
  EXPECT_EQ(t->lease_expires_ms, 1010);
  EXPECT_EQ(store->GetTrial(big, 5000)->state, TrialPhase::kQueued);
}

// A window of a sweep's trials reads as that slice of all of them, across
// rows (done), a range (leased) and the never-leased rest, for a page of a
// sweep of any size.
TEST_F(StoreTest, AWindowOfTrialsIsThatSliceOfAllOfThem) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t id = MustCreate(*store, 200);
  const std::int64_t w = MustRegister(*store, "w");
  ASSERT_EQ(MustClaim(*store, w, 40, 100000, 10).size(), 40u);
  std::vector<TrialOutcome> done;
  for (std::int64_t i = 10; i < 20; ++i) done.push_back(OutcomeFor(id, i));
  MustReport(*store, w, done, 20);
  Result<std::int64_t> next = store->NeverLeasedFrom(id);
  ASSERT_TRUE(next.ok());
  EXPECT_EQ(next.value(), 40);
  Result<std::vector<TrialSummary>> all = store->ListTrials(id);
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 200u);
  for (auto [first, end] : {std::pair<std::int64_t, std::int64_t>{0, 200}, {5, 15}, {15, 45}, {39, 41},
                            {150, 300}, {199, 200}, {200, 210}}) {
    Result<std::vector<TrialSummary>> part = store->ListTrials(id, first, end);
    ASSERT_TRUE(part.ok()) << part.status().message();
    const std::int64_t last = std::min<std::int64_t>(end, 200);
    ASSERT_EQ(static_cast<std::int64_t>(part->size()), std::max<std::int64_t>(last - first, 0)) << first;
    for (std::size_t i = 0; i < part->size(); ++i) {
      const TrialSummary& a = part.value()[i];
      const TrialSummary& b = all.value()[static_cast<std::size_t>(first) + i];
      EXPECT_EQ(a.index, b.index);
      EXPECT_EQ(a.state, b.state) << a.index;
      EXPECT_EQ(a.worker_id, b.worker_id) << a.index;
      EXPECT_EQ(a.done, b.done) << a.index;
      EXPECT_EQ(a.ttf, b.ttf) << a.index;
    }
  }
  EXPECT_EQ(all.value()[12].state, TrialPhase::kDone);
  EXPECT_EQ(all.value()[30].state, TrialPhase::kLeased);
  EXPECT_EQ(all.value()[40].state, TrialPhase::kQueued);
  EXPECT_FALSE(store->NeverLeasedFrom(id + 1).ok());
}

TEST_F(StoreTest, CreateSweepWhoseCallerGaveUpStoresNothing) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  int between = 0;
  Result<std::int64_t> id = store->CreateSweep("gone", "{}", 50000, false, 1000, [&] { return ++between == 1; });
  ASSERT_FALSE(id.ok());
  EXPECT_EQ(id.status().code(), Status::Code::kCancelled);
  EXPECT_TRUE(Contains(id.status().message(), "gave up")) << id.status().message();
  EXPECT_TRUE(store->ListSweeps()->empty());
  {
    RawDb raw(path_);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM sweeps"), 0);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM sweep_specs"), 0);
    EXPECT_EQ(raw.Int("SELECT count(*) FROM trials"), 0);
  }
  EXPECT_EQ(MustGet(*store, MustCreate(*store, 10)).queued, 10);
}

TEST_F(StoreTest, OpenRemovesASweepACrashLeftHalfStored) {
  std::int64_t kept = 0;
  {
    auto store = OpenStore();
    ASSERT_TRUE(store);
    kept = MustCreate(*store, 5);
  }
  {
    // What a vigild of schema 4 or earlier, killed between two chunks of
    // trial rows, left: the sweep, its spec and some trials, but no counts.
    RawDb raw(path_);
    raw.Exec("INSERT INTO sweeps (id, name, state, total, created_ms) VALUES (9, 'half', 'queued', 100, 5)");
    raw.Exec("INSERT INTO sweep_specs (sweep_id, spec_json) VALUES (9, '{}')");
    raw.Exec("INSERT INTO trials (sweep_id, idx) VALUES (9, 0), (9, 1), (9, 2)");
  }
  auto store = OpenStore();
  ASSERT_TRUE(store);
  Result<std::vector<SweepInfo>> all = store->ListSweeps();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 1u);
  EXPECT_EQ(all->front().id, kept);
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM sweeps WHERE id = 9"), 0);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM sweep_specs WHERE sweep_id = 9"), 0);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM trials WHERE sweep_id = 9"), 0);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM trials"), 0);  // the kept sweep's trials have no rows yet
  EXPECT_EQ(MustGet(*store, kept).queued, 5);
}

TEST_F(StoreTest, ClaimWhoseCallerGaveUpLeasesNothing) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 5);
  const std::int64_t w = MustRegister(*store, "w");
  Result<std::vector<Lease>> gone = store->Claim(w, 3, 1000, 2000, 0, nullptr, [] { return true; });
  ASSERT_FALSE(gone.ok());
  EXPECT_EQ(gone.status().code(), Status::Code::kCancelled);
  EXPECT_TRUE(Contains(gone.status().message(), "nothing was leased")) << gone.status().message();
  const SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.leased, 0);
  EXPECT_EQ(info.queued, 5);
  EXPECT_EQ(info.state, SweepState::kQueued);
  EXPECT_EQ(store->GetTrial(s, 0)->attempts, 0);
  // The next claim gets the same trials, as first attempts.
  EXPECT_EQ(MustClaim(*store, w, 3, 1000, 2100), (std::vector<Lease>{{s, 0, 1}, {s, 1, 1}, {s, 2, 1}}));
}

TEST_F(StoreTest, SpecIsReadOnlyByTheViewThatAsksForIt) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::string spec = R"({"name":"s","description":")" + std::string(100000, 'x') + R"("})";
  Result<std::int64_t> id = store->CreateSweep("s", spec, 4, false, 1000);
  ASSERT_TRUE(id.ok()) << id.status().message();
  EXPECT_EQ(MustGet(*store, id.value()).spec_json, "");
  EXPECT_EQ(store->GetSweep(id.value(), SweepView::kWithSpec)->spec_json, spec);
  Result<std::vector<SweepInfo>> all = store->ListSweeps();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 1u);
  EXPECT_EQ(all->front().spec_json, "");
  EXPECT_EQ(all->front().total, 4);
}

TEST_F(StoreTest, RefusesEmptySweep) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  Result<std::int64_t> id = store->CreateSweep("empty", "{}", 0, false, 1000);
  ASSERT_FALSE(id.ok());
  EXPECT_EQ(id.status().code(), Status::Code::kInvalidArgument);
  EXPECT_TRUE(Contains(id.status().message(), "at least one trial"));
}

TEST_F(StoreTest, NotFoundErrorsAreClear) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 2);
  Result<SweepInfo> g = store->GetSweep(99);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), Status::Code::kNotFound);
  EXPECT_EQ(g.status().message(), "get sweep: no sweep 99");
  Result<TrialState> t = store->GetTrial(s, 2);
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.status().message(), "get trial: no trial 2 in sweep " + std::to_string(s));
  EXPECT_EQ(store->Results(99).status().code(), Status::Code::kNotFound);
  EXPECT_EQ(store->Cancel(99, 1).status().code(), Status::Code::kNotFound);
  Result<std::vector<Lease>> c = store->Claim(42, 1, 1000, 1000);
  ASSERT_FALSE(c.ok());
  EXPECT_TRUE(Contains(c.status().message(), "claim: no worker 42"));
  EXPECT_EQ(store->TouchWorker(42, 1).code(), Status::Code::kNotFound);
}

// ---- the queue ----------------------------------------------------------------

TEST_F(StoreTest, ClaimsOldestSweepLowestIndexFirst) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t a = MustCreate(*store, 4, 1000, "a");
  const std::int64_t b = MustCreate(*store, 4, 2000, "b");
  const std::int64_t w = MustRegister(*store, "w");
  std::vector<Lease> l = MustClaim(*store, w, 3, 10000, 3000);
  ASSERT_EQ(l.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(l[i], (Lease{a, i, 1}));
  EXPECT_EQ(MustGet(*store, a).state, SweepState::kRunning);
  EXPECT_EQ(MustGet(*store, b).state, SweepState::kQueued);

  l = MustClaim(*store, w, 3, 10000, 3000);  // the rest of a, then b
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[0], (Lease{a, 3, 1}));
  EXPECT_EQ(l[1], (Lease{b, 0, 1}));
  EXPECT_EQ(l[2], (Lease{b, 1, 1}));
  EXPECT_EQ(MustGet(*store, b).state, SweepState::kRunning);
  Result<TrialState> t = store->GetTrial(b, 1);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kLeased);
  EXPECT_EQ(t->worker_id, w);
  EXPECT_EQ(t->lease_expires_ms, 13000);
  EXPECT_EQ(t->attempts, 1);
  EXPECT_FALSE(t->row.has_value());
  EXPECT_EQ(MustGet(*store, a).leased, 4);
}

TEST_F(StoreTest, TrialWhoseLeasesExpireOnMaxAttemptsWorkersFails) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 2);
  // Trial 0 is leased and abandoned by three workers in turn (a trial that
  // kills whatever runs it: each restart registers a new worker); trial 1
  // is run at the first try.
  std::int64_t now = 10000;
  std::vector<std::int64_t> lost;
  for (int attempt = 1; attempt <= 3; ++attempt) {
    lost.push_back(MustRegister(*store, std::string("w").append(std::to_string(attempt))));
    Result<std::vector<Lease>> l = store->Claim(lost.back(), 1, 1000, now, 3);
    ASSERT_TRUE(l.ok()) << l.status().message();
    ASSERT_EQ(l->size(), 1u);
    EXPECT_EQ(l->front(), (Lease{s, 0, attempt}));
    now += 2000;  // the lease runs out
  }
  const std::int64_t w = MustRegister(*store, "w");
  // The third worker's expiry fails it for good; the claim goes on to trial 1.
  Result<std::vector<Lease>> l = store->Claim(w, 5, 1000, now, 3);
  ASSERT_TRUE(l.ok()) << l.status().message();
  EXPECT_EQ(l.value(), (std::vector<Lease>{{s, 1, 1}}));
  Result<TrialState> t = store->GetTrial(s, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kFailed);
  EXPECT_EQ(t->attempts, 3);
  EXPECT_TRUE(Contains(t->last_error, "leases on 3 different workers (" + std::to_string(lost[0]) + ", " +
                                          std::to_string(lost[1]) + ", " + std::to_string(lost[2]) + ") ran out"))
      << t->last_error;
  EXPECT_EQ(store->Stats().expired_leases, 3);
  // The sweep finishes once its last trial is done: one failed, one done.
  EXPECT_EQ(MustReport(*store, w, {OutcomeFor(s, 1, 1)}, now + 10), std::vector<ReportStatus>{ReportStatus::kStored});
  const SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.failed, 1);
  EXPECT_EQ(info.done, 1);
  EXPECT_NE(info.state, SweepState::kRunning);
  EXPECT_NE(info.state, SweepState::kQueued);
}

// Three claims of one worker that vanished (a claim whose
// caller gave up, a flaky host) are not evidence against the trial. It goes
// back to the queue each time, another worker runs it, and only 3 × the
// limit of expiries in all would end it.
TEST_F(StoreTest, OneWorkerLosingATrialAgainAndAgainDoesNotFailIt) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 1);
  const std::int64_t flaky = MustRegister(*store, "flaky");
  std::int64_t now = 10000;
  for (int attempt = 1; attempt <= 5; ++attempt) {
    Result<std::vector<Lease>> l = store->Claim(flaky, 1, 1000, now, 3);
    ASSERT_TRUE(l.ok()) << l.status().message();
    ASSERT_EQ(l.value(), (std::vector<Lease>{{s, 0, attempt}})) << "attempt " << attempt;
    now += 2000;
  }
  const std::int64_t good = MustRegister(*store, "good");
  std::vector<Lease> l = MustClaim(*store, good, 1, 1000, now);
  ASSERT_EQ(l, (std::vector<Lease>{{s, 0, 6}}));
  Result<TrialState> t = store->GetTrial(s, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kLeased);
  EXPECT_EQ(MustReport(*store, good, {OutcomeFor(s, 0, 6)}, now + 10), std::vector<ReportStatus>{ReportStatus::kStored});
  EXPECT_EQ(MustGet(*store, s).done, 1);

  // Bounded all the same: a second trial lost 9 times by the one worker fails.
  const std::int64_t s2 = MustCreate(*store, 1);
  for (int attempt = 1; attempt <= 9; ++attempt) {
    now += 2000;
    Result<std::vector<Lease>> l2 = store->Claim(flaky, 1, 1000, now, 3);
    ASSERT_TRUE(l2.ok()) << l2.status().message();
    ASSERT_EQ(l2.value(), (std::vector<Lease>{{s2, 0, attempt}})) << "attempt " << attempt;
  }
  now += 2000;
  Result<std::vector<Lease>> none = store->Claim(flaky, 1, 1000, now, 3);
  ASSERT_TRUE(none.ok()) << none.status().message();
  EXPECT_TRUE(none->empty());
  t = store->GetTrial(s2, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kFailed);
  EXPECT_TRUE(Contains(t->last_error, "leases on 1 different workers (" + std::to_string(flaky) + ") ran out, attempt 9"))
      << t->last_error;
}

TEST_F(StoreTest, WithoutALimitExpiredLeasesAreRequeuedForEver) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 1);
  const std::int64_t w = MustRegister(*store, "w");
  for (int attempt = 1; attempt <= 6; ++attempt) {
    const std::vector<Lease> l = MustClaim(*store, w, 1, 1000, 10000 + 2000 * attempt);
    ASSERT_EQ(l, (std::vector<Lease>{{s, 0, attempt}}));
  }
}

TEST_F(StoreTest, ExpiredLeaseIsReleasedAndResultStoredExactlyOnce) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 1);
  const std::int64_t w1 = MustRegister(*store, "w1");
  const std::int64_t w2 = MustRegister(*store, "w2");

  std::vector<Lease> l1 = MustClaim(*store, w1, 10, 1000, 10000);  // expires at 11000
  ASSERT_EQ(l1.size(), 1u);
  EXPECT_TRUE(MustClaim(*store, w2, 10, 1000, 10500).empty());    // still held
  std::vector<Lease> l2 = MustClaim(*store, w2, 10, 1000, 11001);  // expired: re-leased to w2
  ASSERT_EQ(l2.size(), 1u);
  EXPECT_EQ(l2[0], (Lease{s, 0, 2}));
  EXPECT_EQ(store->Stats().expired_leases, 1);

  // w1 learns at its heartbeat that the trial is not its own any more.
  Result<std::vector<Lease>> lost = store->Heartbeat(w1, l1, 1000, 11100);
  ASSERT_TRUE(lost.ok()) << lost.status().message();
  EXPECT_EQ(lost.value(), l1);
  Result<TrialState> t = store->GetTrial(s, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->worker_id, w2);
  EXPECT_TRUE(Contains(t->last_error, "lease of worker " + std::to_string(w1) + " expired"));

  // Both report; the first to arrive is stored, the other changes nothing.
  EXPECT_EQ(MustReport(*store, w2, {OutcomeFor(s, 0, 2)}, 11200), std::vector<ReportStatus>{ReportStatus::kStored});
  EXPECT_EQ(MustReport(*store, w1, {OutcomeFor(s, 0, 1)}, 11300),
            std::vector<ReportStatus>{ReportStatus::kDuplicate});
  EXPECT_EQ(store->Stats().duplicate_reports, 1);
  t = store->GetTrial(s, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kDone);
  EXPECT_EQ(t->worker_id, w2);
  EXPECT_EQ(t->finished_ms, 11200);
  ASSERT_TRUE(t->row.has_value());
  EXPECT_TRUE(SameRow(*t->row, RowFor(0, 2)));
  EXPECT_EQ(t->csv_line, CsvFor(0, 2));
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.state, SweepState::kDone);
  EXPECT_EQ(info.done, 1);
  EXPECT_EQ(info.finished_ms, 11200);
}

TEST_F(StoreTest, LateWorkerReportingFirstWinsToo) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 1);
  const std::int64_t w1 = MustRegister(*store, "w1");
  const std::int64_t w2 = MustRegister(*store, "w2");
  ASSERT_EQ(MustClaim(*store, w1, 1, 1000, 0).size(), 1u);
  ASSERT_EQ(MustClaim(*store, w2, 1, 1000, 5000).size(), 1u);
  // The expired holder finishes first: trials are deterministic, so its
  // result is as good as any.
  EXPECT_EQ(MustReport(*store, w1, {OutcomeFor(s, 0, 1)}, 5100), std::vector<ReportStatus>{ReportStatus::kStored});
  EXPECT_EQ(MustReport(*store, w2, {OutcomeFor(s, 0, 2)}, 5200),
            std::vector<ReportStatus>{ReportStatus::kDuplicate});
  Result<std::vector<TrialRow>> rows = store->Results(s);
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_TRUE(SameRow(rows->front(), RowFor(0, 1)));
  Result<std::vector<Lease>> lost = store->Heartbeat(w2, {Lease{s, 0, 2}}, 1000, 5300);
  ASSERT_TRUE(lost.ok());
  EXPECT_EQ(lost->size(), 1u);  // done: drop it
}

TEST_F(StoreTest, ReportClassifiesEveryOutcome) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 3);
  const std::int64_t w = MustRegister(*store, "w");
  ASSERT_EQ(MustClaim(*store, w, 3, 1000, 0).size(), 3u);
  std::vector<ReportStatus> r = MustReport(
      *store, w, {OutcomeFor(s, 0), OutcomeFor(s, 0, 1), OutcomeFor(s, 7), OutcomeFor(s + 1, 0), OutcomeFor(s, 2)},
      100);
  EXPECT_EQ(r, (std::vector<ReportStatus>{ReportStatus::kStored, ReportStatus::kDuplicate, ReportStatus::kUnknown,
                                          ReportStatus::kUnknown, ReportStatus::kStored}));
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.done, 2);
  EXPECT_EQ(info.leased, 1);
  EXPECT_EQ(info.state, SweepState::kRunning);
  Result<std::vector<ReportStatus>> bad = store->Report(999, {OutcomeFor(s, 1)}, 100);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), Status::Code::kNotFound);
  EXPECT_EQ(MustGet(*store, s).done, 2);  // nothing of the refused batch is stored
}

TEST_F(StoreTest, HeartbeatExtendsOnlyLeasesStillHeld) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 2);
  const std::int64_t w = MustRegister(*store, "w");
  const std::int64_t other = MustRegister(*store, "other");
  std::vector<Lease> held = MustClaim(*store, w, 2, 1000, 0);
  ASSERT_EQ(held.size(), 2u);
  ASSERT_TRUE(store->Release(w, {held[1]}).ok());
  Result<std::vector<Lease>> lost = store->Heartbeat(w, held, 1000, 900);
  ASSERT_TRUE(lost.ok());
  EXPECT_EQ(lost.value(), std::vector<Lease>{held[1]});  // released: not extended
  EXPECT_EQ(store->GetTrial(s, 0)->lease_expires_ms, 1900);
  std::vector<Lease> l = MustClaim(*store, other, 2, 1000, 1500);  // trial 0 still held
  ASSERT_EQ(l.size(), 1u);
  EXPECT_EQ(l[0].index, 1);
  // A lease whose time ran out but which nobody took yet can still be kept.
  lost = store->Heartbeat(w, {held[0]}, 1000, 1950);
  ASSERT_TRUE(lost.ok());
  EXPECT_TRUE(lost->empty());
  EXPECT_EQ(store->GetTrial(s, 0)->lease_expires_ms, 2950);
}

TEST_F(StoreTest, FailRequeuesUntilMaxAttemptsThenFailsTrialAndSweep) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 2);
  const std::int64_t w = MustRegister(*store, "w");
  const std::int64_t other = MustRegister(*store, "other");
  std::vector<Lease> l = MustClaim(*store, w, 2, 1000, 0);
  ASSERT_EQ(l.size(), 2u);
  ASSERT_TRUE(store->Report(w, {OutcomeFor(s, 1)}, 10).ok());

  ASSERT_TRUE(store->Fail(w, s, 0, "segfault in PSO", 2, 20).ok());
  Result<TrialState> t = store->GetTrial(s, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kQueued);
  EXPECT_EQ(t->attempts, 1);
  EXPECT_EQ(t->last_error, "segfault in PSO");

  l = MustClaim(*store, w, 2, 1000, 30);
  ASSERT_EQ(l.size(), 1u);
  EXPECT_EQ(l[0], (Lease{s, 0, 2}));
  // A worker that does not hold the lease cannot fail it.
  ASSERT_TRUE(store->Fail(other, s, 0, "stale", 2, 35).ok());
  EXPECT_EQ(store->GetTrial(s, 0)->state, TrialPhase::kLeased);
  ASSERT_TRUE(store->Fail(w, s, 0, "segfault again", 2, 40).ok());
  t = store->GetTrial(s, 0);
  EXPECT_EQ(t->state, TrialPhase::kFailed);
  EXPECT_EQ(t->attempts, 2);
  EXPECT_EQ(t->last_error, "segfault again");
  EXPECT_EQ(t->finished_ms, 40);
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.state, SweepState::kFailed);
  EXPECT_EQ(info.failed, 1);
  EXPECT_EQ(info.done, 1);
  EXPECT_EQ(info.finished_ms, 40);
  EXPECT_TRUE(MustClaim(*store, w, 2, 1000, 50).empty());
  EXPECT_EQ(store->Fail(w, s, 0, "x", 0, 60).code(), Status::Code::kInvalidArgument);
  EXPECT_EQ(store->Fail(w, s, 9, "x", 2, 60).code(), Status::Code::kNotFound);

  // A result that still arrives from its holder is taken: the trial is
  // done after all and so is the sweep. (The other worker never held it.)
  EXPECT_EQ(MustReport(*store, other, {OutcomeFor(s, 0)}, 65), std::vector<ReportStatus>{ReportStatus::kNotHolder});
  EXPECT_EQ(MustReport(*store, w, {OutcomeFor(s, 0)}, 70), std::vector<ReportStatus>{ReportStatus::kStored});
  info = MustGet(*store, s);
  EXPECT_EQ(info.state, SweepState::kDone);
  EXPECT_EQ(info.failed, 0);
  EXPECT_EQ(info.finished_ms, 70);
}

TEST_F(StoreTest, ReleaseRequeuesWithoutCountingAnAttempt) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 3);
  const std::int64_t w = MustRegister(*store, "w");
  const std::int64_t other = MustRegister(*store, "other");
  std::vector<Lease> l = MustClaim(*store, w, 3, 1000, 0);
  ASSERT_EQ(l.size(), 3u);
  ASSERT_TRUE(store->Release(other, l).ok());  // not other's: ignored
  EXPECT_EQ(MustGet(*store, s).leased, 3);
  ASSERT_TRUE(store->Release(w, {l[0], l[2]}).ok());
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.queued, 2);
  EXPECT_EQ(info.leased, 1);
  Result<TrialState> t = store->GetTrial(s, 2);
  EXPECT_EQ(t->state, TrialPhase::kQueued);
  EXPECT_EQ(t->attempts, 0);
  EXPECT_EQ(t->worker_id, 0);
  l = MustClaim(*store, other, 3, 1000, 10);
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0], (Lease{s, 0, 1}));
  EXPECT_EQ(store->Release(12345, l).code(), Status::Code::kNotFound);
}

TEST_F(StoreTest, CancelStopsClaimsAndCountsDoneTrials) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 10);
  const std::int64_t next = MustCreate(*store, 2, 2000, "next");
  const std::int64_t w = MustRegister(*store, "w");
  std::vector<Lease> l = MustClaim(*store, w, 4, 1000, 0);
  ASSERT_EQ(l.size(), 4u);
  ASSERT_TRUE(store->Report(w, {OutcomeFor(s, 0), OutcomeFor(s, 1), OutcomeFor(s, 2)}, 10).ok());

  Result<std::int64_t> done = store->Cancel(s, 20);
  ASSERT_TRUE(done.ok()) << done.status().message();
  EXPECT_EQ(done.value(), 3);
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.state, SweepState::kCancelled);
  EXPECT_EQ(info.finished_ms, 20);
  EXPECT_EQ(info.done, 3);
  EXPECT_EQ(info.leased, 0);  // the running trial went back to the queue...
  EXPECT_EQ(info.queued, 7);  // ...which nobody takes from any more
  std::vector<Lease> after = MustClaim(*store, w, 10, 1000, 30);
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after[0].sweep_id, next);

  Result<std::vector<Lease>> lost = store->Heartbeat(w, {l[3]}, 1000, 40);
  ASSERT_TRUE(lost.ok());
  EXPECT_EQ(lost.value(), std::vector<Lease>{l[3]});
  // A result that arrives anyway is kept; the sweep stays cancelled.
  EXPECT_EQ(MustReport(*store, w, {OutcomeFor(s, 3)}, 50), std::vector<ReportStatus>{ReportStatus::kStored});
  EXPECT_EQ(MustGet(*store, s).state, SweepState::kCancelled);
  done = store->Cancel(s, 60);
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done.value(), 4);
  EXPECT_EQ(MustGet(*store, s).finished_ms, 20);
  Result<std::vector<TrialRow>> rows = store->Results(s);
  ASSERT_TRUE(rows.ok());
  EXPECT_EQ(rows->size(), 4u);

  // Cancelling a finished sweep changes nothing.
  ASSERT_TRUE(store->Report(w, {OutcomeFor(next, 0), OutcomeFor(next, 1)}, 70).ok());
  EXPECT_EQ(MustGet(*store, next).state, SweepState::kDone);
  done = store->Cancel(next, 80);
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done.value(), 2);
  EXPECT_EQ(MustGet(*store, next).state, SweepState::kDone);
}

TEST_F(StoreTest, SweepGoesQueuedRunningDone) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 5);
  const std::int64_t w = MustRegister(*store, "w");
  EXPECT_EQ(MustGet(*store, s).state, SweepState::kQueued);
  std::vector<Lease> l = MustClaim(*store, w, 5, 1000, 100);
  EXPECT_EQ(MustGet(*store, s).state, SweepState::kRunning);
  std::vector<TrialOutcome> out;
  for (const Lease& x : l) out.push_back(OutcomeFor(s, x.index));
  ASSERT_TRUE(store->Report(w, {out.begin(), out.begin() + 4}, 200).ok());
  EXPECT_EQ(MustGet(*store, s).state, SweepState::kRunning);
  EXPECT_EQ(MustGet(*store, s).finished_ms, 0);
  ASSERT_TRUE(store->Report(w, {out.back()}, 300).ok());
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.state, SweepState::kDone);
  EXPECT_EQ(info.done, 5);
  EXPECT_EQ(info.finished_ms, 300);
}

TEST_F(StoreTest, ListSweepsCountsEachSweep) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t a = MustCreate(*store, 5, 1, "a");
  const std::int64_t b = MustCreate(*store, 3, 2, "b");
  const std::int64_t w = MustRegister(*store, "w");
  ASSERT_EQ(MustClaim(*store, w, 6, 1000, 10).size(), 6u);
  ASSERT_TRUE(store->Report(w, {OutcomeFor(a, 0), OutcomeFor(b, 0)}, 20).ok());
  Result<std::vector<SweepInfo>> all = store->ListSweeps();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ(all.value()[0].id, a);
  EXPECT_EQ(all.value()[0].name, "a");
  EXPECT_EQ(all.value()[0].done, 1);
  EXPECT_EQ(all.value()[0].leased, 4);
  EXPECT_EQ(all.value()[1].id, b);
  EXPECT_EQ(all.value()[1].done, 1);
  EXPECT_EQ(all.value()[1].queued, 2);
}

// ---- results ------------------------------------------------------------------

TEST_F(StoreTest, ExportsCsvLinesInIndexOrderInChunks) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t n = 2500;  // more than one export chunk
  const std::int64_t s = MustCreate(*store, n);
  const std::int64_t w = MustRegister(*store, "w");
  ASSERT_EQ(MustClaim(*store, w, static_cast<int>(n), 100000, 0).size(), static_cast<std::size_t>(n));
  std::vector<TrialOutcome> out;
  for (std::int64_t i = n - 1; i >= 0; --i) {
    if (i != 1234) out.push_back(OutcomeFor(s, (i * 7919) % n));  // scrambled order, one missing
  }
  ASSERT_TRUE(store->Report(w, out, 10).ok());
  std::vector<std::string> lines;
  ASSERT_TRUE(store->ForEachCsvLine(s, [&](const std::string& line) {
                     lines.push_back(line);
                     return true;
                   }).ok());
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(n - 1));
  const std::int64_t missing = (1234 * 7919) % n;
  for (std::int64_t i = 0, k = 0; i < n; ++i) {
    if (i == missing) continue;
    ASSERT_EQ(lines[static_cast<std::size_t>(k++)], CsvFor(i)) << i;
  }
  Result<std::vector<TrialRow>> rows = store->Results(s);
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(rows->size(), static_cast<std::size_t>(n - 1));
  EXPECT_TRUE(SameRow(rows.value()[0], RowFor(0)));
  EXPECT_EQ(rows.value()[1].seed, 0xF000000000000001ULL);

  int calls = 0;
  ASSERT_TRUE(store->ForEachCsvLine(s, [&](const std::string&) { return ++calls < 10; }).ok());
  EXPECT_EQ(calls, 10);
  // The callback may use the store.
  ASSERT_TRUE(store->ForEachCsvLine(s, [&](const std::string&) { return store->GetSweep(s).ok() && false; }).ok());
  EXPECT_EQ(store->ForEachCsvLine(77, [](const std::string&) { return true; }).code(), Status::Code::kNotFound);
}

TEST_F(StoreTest, ReopenedStoreKeepsEverything) {
  std::int64_t s = 0, w = 0;
  {
    auto store = OpenStore();
    ASSERT_TRUE(store);
    s = MustCreate(*store, 6);
    w = MustRegister(*store, "w");
    ASSERT_EQ(MustClaim(*store, w, 6, 1000, 0).size(), 6u);
    ASSERT_TRUE(store->Report(w, {OutcomeFor(s, 0), OutcomeFor(s, 4)}, 10).ok());
    ASSERT_TRUE(store->Fail(w, s, 1, "boom", 1, 20).ok());
    ASSERT_TRUE(store->Fail(w, s, 2, "flaky", 3, 20).ok());
  }
  auto store = OpenStore();
  ASSERT_TRUE(store);
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.state, SweepState::kRunning);
  EXPECT_EQ(info.done, 2);
  EXPECT_EQ(info.failed, 1);
  EXPECT_EQ(info.queued, 1);
  EXPECT_EQ(info.leased, 2);
  Result<TrialState> t = store->GetTrial(s, 4);
  ASSERT_TRUE(t.ok());
  ASSERT_TRUE(t->row.has_value());
  EXPECT_TRUE(SameRow(*t->row, RowFor(4)));
  EXPECT_EQ(t->csv_line, CsvFor(4));
  EXPECT_EQ(store->GetTrial(s, 1)->last_error, "boom");
  EXPECT_EQ(store->GetTrial(s, 3)->worker_id, w);
  // The worker is still known and can carry on.
  ASSERT_TRUE(store->TouchWorker(w, 30).ok());
  EXPECT_EQ(MustClaim(*store, w, 6, 1000, 40).size(), 1u);
}

TEST_F(StoreTest, ConcurrentWorkersNeverShareATrial) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t total = 3000;
  const std::int64_t s = MustCreate(*store, total);
  std::atomic<int> errors{0}, stored{0}, duplicates{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    std::string name = "w";
    name += std::to_string(i);
    const std::int64_t w = MustRegister(*store, name);
    threads.emplace_back([&, w] {
      for (;;) {
        Result<std::vector<Lease>> l = store->Claim(w, 37, 600000, 1000);
        if (!l.ok()) {
          ++errors;
          return;
        }
        if (l->empty()) return;
        std::vector<TrialOutcome> out;
        for (const Lease& x : l.value()) out.push_back(OutcomeFor(x.sweep_id, x.index));
        Result<std::vector<ReportStatus>> r = store->Report(w, out, 1000);
        if (!r.ok()) {
          ++errors;
          return;
        }
        for (ReportStatus st : r.value()) (st == ReportStatus::kStored ? stored : duplicates)++;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(stored.load(), total);
  EXPECT_EQ(duplicates.load(), 0);
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.done, total);
  EXPECT_EQ(info.state, SweepState::kDone);
}

// ---- failures of the process and of the disk --------------------------------

// Runs a worker in a child process that claims and reports in a loop and
// writes each index to a pipe once the Report call that stored it has
// returned (committed). Once `kill_after` indices have arrived, waits
// `delay_us` (to land the kill at a different point of the claim/report
// cycle each time) and kills the child with SIGKILL. Returns the indices the
// child announced.
std::set<std::int64_t> RunWorkerAndKill(const std::string& path, std::int64_t worker, std::size_t kill_after,
                                        int delay_us, std::int64_t clock_start) {
  std::set<std::int64_t> announced;
  int fds[2];
  if (pipe(fds) != 0) {
    ADD_FAILURE() << "pipe: " << std::strerror(errno);
    return announced;
  }
  std::cout.flush();
  const pid_t pid = fork();
  if (pid < 0) {
    ADD_FAILURE() << "fork: " << std::strerror(errno);
    return announced;
  }
  if (pid == 0) {
    close(fds[0]);
    Result<std::unique_ptr<ExperimentStore>> opened = ExperimentStore::Open(path);
    if (!opened.ok()) _exit(2);
    ExperimentStore& store = *opened.value();
    for (std::int64_t now = clock_start;; ++now) {
      Result<std::vector<Lease>> l = store.Claim(worker, 20, 60000, now);
      if (!l.ok()) _exit(3);
      if (l->empty()) _exit(0);
      std::vector<TrialOutcome> out;
      for (const Lease& x : l.value()) out.push_back(OutcomeFor(x.sweep_id, x.index));
      if (!store.Report(worker, out, now).ok()) _exit(4);
      std::string msg;
      for (const Lease& x : l.value()) msg += std::to_string(x.index) + "\n";
      if (write(fds[1], msg.data(), msg.size()) != static_cast<ssize_t>(msg.size())) _exit(5);
    }
  }
  close(fds[1]);
  std::string pending;
  bool killed = false;
  char buf[4096];
  for (;;) {
    const ssize_t got = read(fds[0], buf, sizeof buf);
    if (got <= 0) break;
    pending.append(buf, static_cast<std::size_t>(got));
    std::size_t nl;
    while ((nl = pending.find('\n')) != std::string::npos) {
      announced.insert(std::stoll(pending.substr(0, nl)));
      pending.erase(0, nl + 1);
    }
    if (!killed && announced.size() >= kill_after) {
      if (delay_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
      kill(pid, SIGKILL);
      killed = true;
    }
  }
  close(fds[0]);
  int status = 0;
  EXPECT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
      << "the child was not killed: it ended by itself with status " << status;
  return announced;
}

// vigild killed at arbitrary moments, three times: every result the child
// saw committed is there, nothing is half-stored, and the sweep then
// completes with exactly one result per trial.
TEST_F(StoreTest, KilledProcessLosesNoCommittedResult) {
  const std::int64_t total = 20000;
  std::int64_t s = 0, w = 0;
  {
    auto store = OpenStore();
    ASSERT_TRUE(store);
    s = MustCreate(*store, total);
    w = MustRegister(*store, "doomed");
  }
  std::set<std::int64_t> announced;
  const int delays_us[] = {0, 1700, 3300};
  for (int round = 0; round < 3; ++round) {
    std::set<std::int64_t> got =
        RunWorkerAndKill(path_, w, 1000, delays_us[round], 2000 + 1000 * static_cast<std::int64_t>(round));
    ASSERT_GE(got.size(), 1000u);
    announced.insert(got.begin(), got.end());

    auto store = OpenStore();
    ASSERT_TRUE(store);
    for (std::int64_t idx : announced) {
      Result<TrialState> t = store->GetTrial(s, idx);
      ASSERT_TRUE(t.ok()) << t.status().message();
      ASSERT_EQ(t->state, TrialPhase::kDone) << "announced result " << idx << " was lost";
      ASSERT_TRUE(SameRow(*t->row, RowFor(idx)));
      ASSERT_EQ(t->csv_line, CsvFor(idx));
    }
    SweepInfo info = MustGet(*store, s);
    EXPECT_GE(info.done, static_cast<std::int64_t>(announced.size()));
    // At most one batch per kill committed without being announced.
    EXPECT_LE(info.done, static_cast<std::int64_t>(announced.size()) + 20 * (round + 1));
    EXPECT_EQ(info.queued + info.leased + info.done + info.failed, total);
    EXPECT_EQ(CountMismatches(path_), "");
    Result<std::vector<TrialRow>> rows = store->Results(s);
    ASSERT_TRUE(rows.ok());
    ASSERT_EQ(static_cast<std::int64_t>(rows->size()), info.done);
    for (const TrialRow& r : rows.value()) ASSERT_TRUE(SameRow(r, RowFor(r.repeat))) << r.repeat;
    std::cout << "[ info ] round " << round << ": killed after " << got.size() << " announced results; "
              << info.done << " stored in all, " << info.leased << " leased by the dead worker\n";
  }

  // The dead worker's leases expire and its trials run again.
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t w2 = MustRegister(*store, "survivor", 100000);
  for (;;) {
    std::vector<Lease> l = MustClaim(*store, w2, 500, 60000, 100000);
    if (l.empty()) break;
    std::vector<TrialOutcome> out;
    for (const Lease& x : l) out.push_back(OutcomeFor(x.sweep_id, x.index));
    for (ReportStatus r : MustReport(*store, w2, out, 100000)) ASSERT_EQ(r, ReportStatus::kStored);
  }
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.state, SweepState::kDone);
  EXPECT_EQ(info.done, total);
  EXPECT_EQ(store->Stats().duplicate_reports, 0);
}

// A full disk, for real: a small tmpfs, filled up. Mounting needs root; as
// root chmod cannot make a folder read-only, so this is the way to get a
// genuine write failure. Skipped without the privilege.
TEST_F(StoreTest, FullDiskIsIoErrorReadsWorkAndStoreRecovers) {
  const fs::path mnt = dir_ / "small";
  fs::create_directories(mnt);
  if (mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=16m") != 0) {
    GTEST_SKIP() << "cannot mount a small tmpfs (needs root): " << std::strerror(errno);
  }
  struct Unmount {
    fs::path p;
    ~Unmount() { umount2(p.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::string db = (mnt / "vigil.db").string();
  const fs::path filler = mnt / "filler";
  {
    Result<std::unique_ptr<ExperimentStore>> opened = ExperimentStore::Open(db);
    ASSERT_TRUE(opened.ok()) << opened.status().message();
    ExperimentStore& store = *opened.value();
    const std::int64_t s = MustCreate(store, 100);
    const std::int64_t w = MustRegister(store, "w");
    ASSERT_EQ(MustClaim(store, w, 10, 60000, 2000).size(), 10u);
    ASSERT_TRUE(store.Report(w, {OutcomeFor(s, 0), OutcomeFor(s, 1)}, 2000).ok());

    {
      std::FILE* f = std::fopen(filler.c_str(), "wb");
      ASSERT_NE(f, nullptr);
      std::vector<char> block(1 << 16, 'x');
      while (std::fwrite(block.data(), 1, block.size(), f) == block.size()) {
      }
      std::fclose(f);
    }
    Result<std::int64_t> big = store.CreateSweep("big", "{}", 50000, false, 3000);
    ASSERT_FALSE(big.ok());
    EXPECT_EQ(big.status().code(), Status::Code::kIoError);
    EXPECT_TRUE(Contains(big.status().message(), "create sweep: "));
    EXPECT_TRUE(Contains(big.status().message(), "disk is full"));
    std::cout << "[ info ] " << big.status().message() << "\n";

    // Reads still work and see the state before the failure.
    SweepInfo info = MustGet(store, s);
    EXPECT_EQ(info.done, 2);
    EXPECT_EQ(info.leased, 8);
    Result<std::vector<SweepInfo>> all = store.ListSweeps();
    ASSERT_TRUE(all.ok()) << all.status().message();
    EXPECT_EQ(all->size(), 1u);
    ASSERT_TRUE(store.Results(s).ok());

    // Space returns: the same store, with no reopen, works again.
    fs::remove(filler);
    Result<std::int64_t> again = store.CreateSweep("big", "{}", 50000, false, 4000);
    ASSERT_TRUE(again.ok()) << again.status().message();
    EXPECT_EQ(MustGet(store, again.value()).queued, 50000);
    ASSERT_TRUE(store.Report(w, {OutcomeFor(s, 2)}, 4000).ok());
    EXPECT_EQ(MustGet(store, s).done, 3);
  }
  EXPECT_EQ(CountMismatches(db), "");
}

// Writes() says how the real writes fare: failing from the first write
// that meets the full disk (told to the observer once, however many
// writes fail), not mended by a probe or a write while the disk is still
// full, mended (told once) by the first write with the reserve free. A
// sweep too big for a disk with room is the caller's problem, no failure.
TEST_F(StoreTest, WritesFailFromTheFirstFullDiskWriteUntilOneSucceedsWithRoom) {
  const fs::path mnt = dir_ / "small";
  fs::create_directories(mnt);
  if (mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=16m") != 0) {
    GTEST_SKIP() << "cannot mount a small tmpfs (needs root): " << std::strerror(errno);
  }
  struct Unmount {
    fs::path p;
    ~Unmount() { umount2(p.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const fs::path filler = mnt / "filler";
  Result<std::unique_ptr<ExperimentStore>> opened = ExperimentStore::Open((mnt / "vigil.db").string());
  ASSERT_TRUE(opened.ok()) << opened.status().message();
  ExperimentStore& store = *opened.value();
  std::vector<WriteHealth> told;
  store.OnWritesChange([&](const WriteHealth& w) { told.push_back(w); });
  const std::int64_t w = MustRegister(store, "w");
  EXPECT_FALSE(store.CreateSweep("huge", "{}", std::int64_t{1} << 40, false, 1000).ok());  // too big, not full
  EXPECT_FALSE(store.Writes().failing);
  store.ProbeWrites();  // nothing to probe
  EXPECT_TRUE(told.empty());

  {
    std::FILE* f = std::fopen(filler.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::setvbuf(f, nullptr, _IONBF, 0);
    std::vector<char> block(1 << 16, 'x');
    for (std::size_t size = block.size(); size > 0; size /= 2) {
      while (std::fwrite(block.data(), 1, size, f) == size) {
      }
      std::clearerr(f);
    }
    std::fclose(f);
  }
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(store.CreateSweep("s", "{}", 10, false, 2000 + i).ok());
  WriteHealth h = store.Writes();
  EXPECT_TRUE(h.failing);
  EXPECT_EQ(h.failed, 3);
  EXPECT_TRUE(Contains(h.error, "create sweep: ")) << h.error;
  EXPECT_TRUE(Contains(h.error, "disk is full")) << h.error;
  ASSERT_EQ(told.size(), 1u);
  EXPECT_TRUE(told[0].failing);
  // Small writes may still commit into WAL pages SQLite holds: no recovery
  // while the disk is full all the same.
  (void)store.TouchWorker(w, 2500);
  store.ProbeWrites();
  EXPECT_TRUE(store.Writes().failing);
  EXPECT_EQ(told.size(), 1u);
  const std::int64_t failed = store.Writes().failed;  // 3, or 4 if the touch failed too
  EXPECT_GE(failed, 3);

  fs::remove(filler);
  store.ProbeWrites();  // no client write needed to see it mend
  EXPECT_FALSE(store.Writes().failing);
  ASSERT_EQ(told.size(), 2u);
  EXPECT_FALSE(told[1].failing);
  EXPECT_EQ(told[1].failed, failed);
  EXPECT_TRUE(Contains(told[1].error, "disk is full")) << told[1].error;
  ASSERT_TRUE(store.CreateSweep("s", "{}", 10, false, 3000).ok());
  EXPECT_EQ(told.size(), 2u);
}

// A read-only folder, for real: a read-only bind mount of the folder on
// itself (root ignores permission bits; needs root, skipped otherwise). A
// store that was open refuses every write with the read-only error and
// keeps reading; a store opened on the read-only folder opens read-only,
// reads, refuses writes, and writes again once the folder is writable —
// the same object, no reopening by the caller.
TEST_F(StoreTest, ReadOnlyFolderRefusesWritesAndAStoreOpenedReadOnlyRecovers) {
  const fs::path folder = fs::path(path_).parent_path();
  std::int64_t s = 0, w = 0;
  std::unique_ptr<ExperimentStore> store = OpenStore();
  ASSERT_TRUE(store);
  s = MustCreate(*store, 10);
  w = MustRegister(*store, "w");
  ASSERT_EQ(MustClaim(*store, w, 4, 60000, 2000).size(), 4u);
  MustReport(*store, w, {OutcomeFor(s, 0)}, 2000);

  if (mount(folder.c_str(), folder.c_str(), nullptr, MS_BIND, nullptr) != 0) {
    GTEST_SKIP() << "cannot bind-mount a folder (needs root): " << std::strerror(errno);
  }
  struct Unmount {
    fs::path p;
    bool on = true;
    ~Unmount() {
      if (on) umount2(p.c_str(), MNT_DETACH);
    }
  } unmount{folder};
  ASSERT_EQ(mount(nullptr, folder.c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr), 0)
      << std::strerror(errno);

  // The open store: writes refused, reads served.
  Result<std::int64_t> refused = store->CreateSweep("x", "{}", 5, false, 3000);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), Status::Code::kIoError);
  EXPECT_TRUE(Contains(refused.status().message(), "create sweep: "));
  EXPECT_TRUE(Contains(refused.status().message(), "read-only"));
  EXPECT_TRUE(Contains(refused.status().message(), path_));
  EXPECT_FALSE(store->Report(w, {OutcomeFor(s, 1)}, 3000).ok());
  EXPECT_FALSE(store->Claim(w, 1, 60000, 3000).ok());
  EXPECT_FALSE(store->Heartbeat(w, {}, 60000, 3000).ok());
  EXPECT_EQ(MustGet(*store, s).done, 1);
  ASSERT_TRUE(store->Results(s).ok());

  // Opened on the read-only folder (as by a vigild restarted on it).
  store.reset();
  store = OpenStore();
  ASSERT_TRUE(store);
  Result<StoreSettings> settings = store->Settings();
  ASSERT_TRUE(settings.ok()) << settings.status().message();
  EXPECT_TRUE(settings->read_only);
  EXPECT_EQ(MustGet(*store, s).done, 1);
  refused = store->CreateSweep("x", "{}", 5, false, 4000);
  ASSERT_FALSE(refused.ok());
  EXPECT_TRUE(Contains(refused.status().message(), "read-only"));

  // Writable again: the same store writes.
  ASSERT_EQ(umount2(folder.c_str(), MNT_DETACH), 0) << std::strerror(errno);
  unmount.on = false;
  Result<std::int64_t> again = store->CreateSweep("x", "{}", 5, false, 5000);
  ASSERT_TRUE(again.ok()) << again.status().message();
  EXPECT_EQ(MustReport(*store, w, {OutcomeFor(s, 1)}, 5000), std::vector<ReportStatus>{ReportStatus::kStored});
  EXPECT_EQ(MustGet(*store, s).done, 2);
  settings = store->Settings();
  ASSERT_TRUE(settings.ok());
  EXPECT_FALSE(settings->read_only);
}

// A new sweep needs room on the disk: refused, naming the disk and the
// sizes, when the disk has less than the reserve plus the sweep's rows.
TEST_F(StoreTest, SweepTooLargeForTheFreeSpaceIsRefused) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  // Some petabytes of queued rows: no disk has room for that.
  Result<std::int64_t> huge = store->CreateSweep("huge", "{}", std::int64_t{1} << 50, false, 1000);
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.status().code(), Status::Code::kIoError);
  EXPECT_TRUE(Contains(huge.status().message(), "disk is full"));
  EXPECT_TRUE(Contains(huge.status().message(), path_));
  Result<std::vector<SweepInfo>> all = store->ListSweeps();
  ASSERT_TRUE(all.ok());
  EXPECT_TRUE(all->empty());
  EXPECT_GT(MustCreate(*store, 10), 0);
}


// ---- version 2: map hashes, and a worker's faults apart from its trials' -------

// A database written by a vigild of schema version 1, with a sweep, a
// worker and a stored result, opened by this one: upgraded in place, the
// rows kept, the new columns empty.
TEST_F(StoreTest, UpgradesAVersionOneDatabaseKeepingItsRows) {
  fs::create_directories(fs::path(path_).parent_path());
  // A line as version 1 wrote it: the fields of today's header up to
  // node_idleness (no map_sha256, no patrol metrics after it).
  const std::size_t fields = SplitCsvRecord(TrialCsvHeader()).size();
  const std::size_t later = 6 + 13;  // map_sha256, the five patrol metrics and the 13 role columns
  const std::string old_line = std::string(fields - later - 1, ',') + "\n";
  {
    RawDb raw(path_);
    raw.Exec("PRAGMA journal_mode = WAL");
    const std::vector<Migration> v1(SchemaMigrations().begin(), SchemaMigrations().begin() + 1);
    Result<int> r = ApplyMigrations(raw.get(), v1, path_, 0);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ASSERT_EQ(r.value(), 1);
    raw.Exec("INSERT INTO sweeps (id, name, spec_json, state, total, created_ms) VALUES (1, 'old', '{}', 'running', 2, 5)");
    raw.Exec("INSERT INTO sweep_counts (sweep_id, queued) VALUES (1, 2)");
    raw.Exec("INSERT INTO trials (sweep_id, idx) VALUES (1, 0), (1, 1)");
    raw.Exec("INSERT INTO workers (id, name, host, threads, registered_ms, last_seen_ms) VALUES (1, 'w', 'h', 1, 5, 5)");
    raw.Exec("UPDATE trials SET state = 'done', worker_id = 1, map = 'cumberland', n = 6, k = 1, algorithm = 'pso', "
             "comm_range = '4', pm = 1, source = 'open', repeat = 0, seed = 9, idleness = 1.5, ttf = 10, found = 1, "
             "csv_line = '" + old_line + "', finished_ms = 6 WHERE idx = 0");
  }
  auto store = OpenStore();
  ASSERT_TRUE(store);
  EXPECT_EQ(store->Settings()->schema_version, ExperimentStore::LatestSchemaVersion());
  EXPECT_EQ(store->GetSweep(1, SweepView::kWithSpec)->spec_json, "{}");  // moved to sweep_specs (v4)
  Result<TrialState> t = store->GetTrial(1, 0);
  ASSERT_TRUE(t.ok()) << t.status().message();
  ASSERT_TRUE(t->row.has_value());
  EXPECT_EQ(t->row->map, "cumberland");
  EXPECT_EQ(t->row->map_sha256, "");  // stored before there were hashes
  EXPECT_EQ(t->csv_line, old_line);
  Result<std::vector<WorkerRecord>> workers = store->ListWorkers(10);
  ASSERT_TRUE(workers.ok());
  ASSERT_EQ(workers->size(), 1u);
  EXPECT_TRUE(workers->front().health.healthy());
  EXPECT_EQ(workers->front().health.errors, 0);
  // And it works on: the second trial is claimed and stored with its hash.
  std::vector<Lease> l = MustClaim(*store, 1, 5, 1000, 100);
  ASSERT_EQ(l, (std::vector<Lease>{{1, 1, 1}}));
  TrialOutcome o = OutcomeFor(1, 1);
  o.row.map_sha256 = std::string(64, 'a');
  EXPECT_EQ(MustReport(*store, 1, {o}, 200), std::vector<ReportStatus>{ReportStatus::kStored});
  EXPECT_EQ(MustGet(*store, 1).state, SweepState::kDone);
  // The export fits today's header: the old line gets an empty map_sha256
  // field and empty patrol metrics, the new one is as reported.
  std::vector<std::string> lines;
  ASSERT_TRUE(store->ForEachCsvLine(1, [&](const std::string& line) {
                      lines.push_back(line);
                      return true;
                    }).ok());
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], old_line.substr(0, old_line.size() - 1) + std::string(later, ',') + "\n");
  EXPECT_EQ(SplitCsvRecord(lines[0]).size(), fields);
  EXPECT_EQ(lines[1], o.csv_line);
}

TEST_F(StoreTest, StoresEachResultsMapHash) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 2);
  const std::int64_t w = MustRegister(*store, "w");
  ASSERT_EQ(MustClaim(*store, w, 2, 1000, 0).size(), 2u);
  TrialOutcome a = OutcomeFor(s, 0), b = OutcomeFor(s, 1);
  a.row.map_sha256 = std::string(64, 'e');
  EXPECT_EQ(MustReport(*store, w, {a, b}, 10), (std::vector<ReportStatus>{ReportStatus::kStored, ReportStatus::kStored}));
  EXPECT_EQ(store->GetTrial(s, 0)->row->map_sha256, std::string(64, 'e'));
  EXPECT_EQ(store->GetTrial(s, 1)->row->map_sha256, "");
  Result<std::vector<TrialRow>> rows = store->Results(s);
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_EQ(rows->at(0).map_sha256, std::string(64, 'e'));
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM trials WHERE map_sha256 IS NULL"), 1);  // "" is stored as NULL
}

// A trial's own error is confirmed by a second worker: then it fails at
// once, long before max_attempts; meanwhile the worker that reported it is
// given other trials first.
TEST_F(StoreTest, TrialFailsAfterErrorsOnTwoDifferentWorkers) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 2);
  const std::int64_t w1 = MustRegister(*store, "w1");
  const std::int64_t w2 = MustRegister(*store, "w2");
  ASSERT_EQ(MustClaim(*store, w1, 1, 1000, 0), (std::vector<Lease>{{s, 0, 1}}));
  ASSERT_TRUE(store->Fail(w1, s, 0, "k: 13 exceeds n", 10, 10).ok());
  EXPECT_EQ(store->GetTrial(s, 0)->state, TrialPhase::kQueued);
  // w1 gets trial 1, although trial 0 has the lower index...
  ASSERT_EQ(MustClaim(*store, w1, 1, 1000, 20), (std::vector<Lease>{{s, 1, 1}}));
  // ...and w2 gets trial 0, and hits the same error: failed for good.
  ASSERT_EQ(MustClaim(*store, w2, 5, 1000, 30), (std::vector<Lease>{{s, 0, 2}}));
  ASSERT_TRUE(store->Fail(w2, s, 0, "k: 13 exceeds n", 10, 40).ok());
  Result<TrialState> t = store->GetTrial(s, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kFailed);
  EXPECT_EQ(t->attempts, 2);
  EXPECT_EQ(t->last_error, "k: 13 exceeds n (failed on workers " + std::to_string(w1) + " and " +
                               std::to_string(w2) + ")");
  EXPECT_EQ(t->finished_ms, 40);
  ASSERT_TRUE(store->Report(w1, {OutcomeFor(s, 1)}, 50).ok());
  EXPECT_EQ(MustGet(*store, s).state, SweepState::kFailed);
}

// One worker alone: its errors of a trial count up to max_attempts (the
// trial comes back to it once nothing else is queued), and only then fail it.
TEST_F(StoreTest, ErrorsOnOneWorkerFailATrialOnlyAtMaxAttempts) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 1);
  const std::int64_t w = MustRegister(*store, "w");
  for (int attempt = 1; attempt <= 3; ++attempt) {
    ASSERT_EQ(MustClaim(*store, w, 4, 1000, attempt * 100), (std::vector<Lease>{{s, 0, attempt}}));
    ASSERT_TRUE(store->Fail(w, s, 0, "bad parameters", 3, attempt * 100 + 10).ok());
    EXPECT_EQ(store->GetTrial(s, 0)->state, attempt < 3 ? TrialPhase::kQueued : TrialPhase::kFailed);
  }
  EXPECT_EQ(store->GetTrial(s, 0)->last_error, "bad parameters");
  EXPECT_EQ(MustGet(*store, s).state, SweepState::kFailed);
}

// An environment error gives the leases back without charging the trials:
// no attempt, no failure, however often it happens (more often than
// max_attempts here); the worker carries the error.
TEST_F(StoreTest, WorkerErrorReleasesTheLeasesAndNeverFailsTheTrial) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 2);
  const std::int64_t w = MustRegister(*store, "w");
  const WorkerErrorPolicy no_pause{/*pause_after=*/0, 1000, 1000};
  for (int i = 1; i <= 5; ++i) {
    std::vector<Lease> l = MustClaim(*store, w, 2, 1000, i * 100);
    ASSERT_EQ(l, (std::vector<Lease>{{s, 0, 1}, {s, 1, 1}})) << "round " << i;  // attempt 1 every time
    Result<WorkerHealth> h = store->ReportWorkerError(w, l, "map cumberland: cannot fetch it", no_pause, i * 100 + 5);
    ASSERT_TRUE(h.ok()) << h.status().message();
    EXPECT_EQ(h->errors, i);
    EXPECT_EQ(h->recent_errors, i);
    EXPECT_FALSE(h->healthy());
  }
  Result<TrialState> t = store->GetTrial(s, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kQueued);
  EXPECT_EQ(t->attempts, 0);
  EXPECT_EQ(t->last_error, "");  // the trial was not at fault
  const SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.queued, 2);
  EXPECT_EQ(info.failed, 0);
  EXPECT_EQ(store->Stats().worker_errors, 5);
  Result<std::vector<WorkerRecord>> workers = store->ListWorkers(10);
  ASSERT_TRUE(workers.ok());
  EXPECT_EQ(workers->front().health.last_error, "map cumberland: cannot fetch it");
  EXPECT_EQ(workers->front().health.last_error_ms, 505);
  EXPECT_EQ(workers->front().health.paused_until_ms, 0);
  // Leases it does not hold are not released; an unknown worker is NotFound.
  const std::int64_t other = MustRegister(*store, "other");
  std::vector<Lease> l = MustClaim(*store, other, 1, 1000, 600);
  ASSERT_TRUE(store->ReportWorkerError(w, l, "x", no_pause, 610).ok());
  EXPECT_EQ(store->GetTrial(s, 0)->state, TrialPhase::kLeased);
  EXPECT_EQ(store->ReportWorkerError(4242, {}, "x", no_pause, 620).status().code(), Status::Code::kNotFound);
}

// A worker that keeps failing is given nothing for a while — longer with
// every further error, up to the cap — while other workers claim as usual;
// a stored result of it makes it healthy again.
TEST_F(StoreTest, FailingWorkerIsPausedUntilItsPauseEndsOrAResultIsStored) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 10);
  const std::int64_t bad = MustRegister(*store, "bad");
  const std::int64_t good = MustRegister(*store, "good");
  const WorkerErrorPolicy policy{/*pause_after=*/2, /*pause_ms=*/1000, /*max_pause_ms=*/4000};
  auto fail_once = [&](std::int64_t now) {
    std::vector<Lease> l = MustClaim(*store, bad, 1, 100000, now);
    EXPECT_EQ(l.size(), 1u);
    Result<WorkerHealth> h = store->ReportWorkerError(bad, l, "out of memory", policy, now);
    EXPECT_TRUE(h.ok()) << h.status().message();
    return h.ok() ? h.value() : WorkerHealth();
  };
  const std::vector<Lease> kept = MustClaim(*store, bad, 1, 100000, 500);  // it runs this one meanwhile
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(fail_once(1000).paused_until_ms, 0);  // one error: not yet
  EXPECT_EQ(fail_once(2000).paused_until_ms, 3000);  // the second: 1 s

  WorkerHealth paused;
  Result<std::vector<Lease>> c = store->Claim(bad, 5, 100000, 2500, 0, &paused);
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_TRUE(c->empty()) << "a paused worker was given trials";
  EXPECT_EQ(paused.paused_until_ms, 3000);
  EXPECT_EQ(paused.recent_errors, 2);
  EXPECT_EQ(paused.last_error, "out of memory");
  EXPECT_EQ(MustClaim(*store, good, 1, 100000, 2500).size(), 1u);  // others are served
  Result<ExperimentStore::Totals> totals = store->CountTotals(0);
  ASSERT_TRUE(totals.ok());
  EXPECT_EQ(totals->workers_seen, 2);
  EXPECT_EQ(totals->workers_unhealthy, 1);

  EXPECT_EQ(fail_once(3000).paused_until_ms, 5000);   // paused over: claims again; third error, 2 s
  EXPECT_EQ(fail_once(5000).paused_until_ms, 9000);   // 4 s
  EXPECT_EQ(fail_once(9000).paused_until_ms, 13000);  // 8 s, capped at 4 s

  // It reports a result (of a trial it held from before): healthy again.
  EXPECT_EQ(MustReport(*store, bad, {OutcomeFor(s, kept[0].index)}, 9200),
            std::vector<ReportStatus>{ReportStatus::kStored});
  Result<std::vector<WorkerRecord>> workers = store->ListWorkers(10);
  ASSERT_TRUE(workers.ok());
  for (const WorkerRecord& r : workers.value()) {
    if (r.id != bad) continue;
    EXPECT_TRUE(r.health.healthy());
    EXPECT_EQ(r.health.paused_until_ms, 0);
    EXPECT_EQ(r.health.errors, 5);  // the total stays
    EXPECT_EQ(r.health.last_error, "out of memory");
  }
  EXPECT_EQ(MustClaim(*store, bad, 1, 100000, 9300).size(), 1u);
}


// A result is taken only from a worker the trial was leased to: its holder
// (in a range or by its row), also once the lease's time ran out and
// nobody claimed since, or a worker whose lease of it expired. Anyone
// else's is refused and changes nothing: not the trial, not its counts.
TEST_F(StoreTest, ResultIsTakenOnlyFromAWorkerTheTrialWasLeasedTo) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 4);
  const std::int64_t a = MustRegister(*store, "a");
  const std::int64_t b = MustRegister(*store, "b");
  const std::int64_t c = MustRegister(*store, "c");
  ASSERT_EQ(MustClaim(*store, a, 2, 1000, 0).size(), 2u);  // trials 0, 1: a's range
  ASSERT_EQ(MustClaim(*store, b, 1, 1000, 0).size(), 1u);  // trial 2: b's range

  // b reports a's trial of a range, c one of b's: refused, nothing changes.
  EXPECT_EQ(MustReport(*store, b, {OutcomeFor(s, 0, 7)}, 10), std::vector<ReportStatus>{ReportStatus::kNotHolder});
  EXPECT_EQ(MustReport(*store, c, {OutcomeFor(s, 2, 7)}, 10), std::vector<ReportStatus>{ReportStatus::kNotHolder});
  SweepInfo info = MustGet(*store, s);
  EXPECT_EQ(info.done, 0);
  EXPECT_EQ(info.leased, 3);
  Result<TrialState> t = store->GetTrial(s, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kLeased);
  EXPECT_EQ(t->worker_id, a);

  // A trial given back and leased again by its row: the new holder's.
  ASSERT_TRUE(store->Release(a, {Lease{s, 1, 1}}).ok());
  ASSERT_EQ(MustClaim(*store, c, 1, 1000, 20).size(), 1u);
  EXPECT_EQ(store->GetTrial(s, 1)->worker_id, c);
  EXPECT_EQ(MustReport(*store, a, {OutcomeFor(s, 1, 7)}, 30), std::vector<ReportStatus>{ReportStatus::kNotHolder});
  EXPECT_EQ(MustReport(*store, b, {OutcomeFor(s, 1, 7)}, 30), std::vector<ReportStatus>{ReportStatus::kNotHolder});
  EXPECT_EQ(MustReport(*store, c, {OutcomeFor(s, 1)}, 30), std::vector<ReportStatus>{ReportStatus::kStored});

  // The lease's time ran out and nobody claimed since: still its holder's
  // (the trial would go back to the queue only at the next claim).
  EXPECT_EQ(MustReport(*store, a, {OutcomeFor(s, 0)}, 5000), std::vector<ReportStatus>{ReportStatus::kStored});
  // Expired and re-leased: the old holder's late result is taken too, and
  // the new holder's is then a duplicate; a stranger's is refused.
  ASSERT_EQ(MustClaim(*store, c, 2, 1000, 5000).size(), 2u);  // trial 2 (b's range expired) and 3
  EXPECT_EQ(store->GetTrial(s, 2)->worker_id, c);
  EXPECT_EQ(MustReport(*store, a, {OutcomeFor(s, 2, 7)}, 5100), std::vector<ReportStatus>{ReportStatus::kNotHolder});
  EXPECT_EQ(MustReport(*store, b, {OutcomeFor(s, 2)}, 5100), std::vector<ReportStatus>{ReportStatus::kStored});
  EXPECT_EQ(MustReport(*store, c, {OutcomeFor(s, 2, 1)}, 5200), std::vector<ReportStatus>{ReportStatus::kDuplicate});
  EXPECT_EQ(MustReport(*store, c, {OutcomeFor(s, 3)}, 5200), std::vector<ReportStatus>{ReportStatus::kStored});
  Result<std::vector<TrialRow>> rows = store->Results(s);
  ASSERT_TRUE(rows.ok());
  ASSERT_EQ(rows->size(), 4u);
  for (const TrialRow& r : rows.value()) EXPECT_TRUE(SameRow(r, RowFor(&r - rows->data(), 0)));
  EXPECT_EQ(MustGet(*store, s).state, SweepState::kDone);
}

// Registration forgets the workers silent for longer than forget_after_ms
// (deleting the ones that never held a lease; the others only stop being
// listed and counted) and refuses, storing nothing, while max_workers
// workers heard from since then have not left.
TEST_F(StoreTest, RegistrationForgetsSilentWorkersAndRefusesBeyondItsCap) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const WorkerRoster roster{/*forget_after_ms=*/10000, /*max_workers=*/3};
  const std::int64_t s = MustCreate(*store, 2);
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 3; ++i) {
    std::string name = "w";
    name += std::to_string(i);
    Result<std::int64_t> id = store->RegisterWorker(name, "h", 1, 1000, roster);
    ASSERT_TRUE(id.ok()) << id.status().message();
    ids.push_back(id.value());
  }
  ASSERT_EQ(MustClaim(*store, ids[0], 1, 100000, 2000).size(), 1u);  // w0 holds a lease from now on
  Result<std::int64_t> full = store->RegisterWorker("w3", "h", 1, 3000, roster);
  ASSERT_FALSE(full.ok());
  EXPECT_EQ(full.status().code(), Status::Code::kResourceExhausted);
  EXPECT_NE(full.status().message().find("--max-workers 3"), std::string::npos) << full.status().message();
  RawDb raw(path_);
  EXPECT_EQ(raw.Int("SELECT count(*) FROM workers"), 3);

  // One that left does not count.
  ASSERT_TRUE(store->Leave(ids[2], 4000).ok());
  EXPECT_EQ(raw.Int("SELECT count(*) FROM workers"), 2);  // it never held a lease: gone at once
  Result<std::int64_t> fourth = store->RegisterWorker("w3", "h", 1, 4000, roster);
  ASSERT_TRUE(fourth.ok()) << fourth.status().message();

  // 10 s later w0 (leased) and w1 are silent: w1's row goes, w0's stays
  // (its trial names it), neither is listed or counted.
  ASSERT_TRUE(store->TouchWorker(fourth.value(), 13000).ok());
  Result<std::int64_t> fifth = store->RegisterWorker("w4", "h", 1, 13000, roster);
  ASSERT_TRUE(fifth.ok()) << fifth.status().message();
  EXPECT_EQ(raw.Int("SELECT count(*) FROM workers"), 3);
  std::string kept = "SELECT count(*) FROM workers WHERE id = ";
  kept += std::to_string(ids[0]);
  EXPECT_EQ(raw.Int(kept), 1);
  Result<std::vector<WorkerRecord>> listed = store->ListWorkers(100, 13000 - roster.forget_after_ms);
  ASSERT_TRUE(listed.ok());
  std::vector<std::int64_t> listed_ids;
  for (const WorkerRecord& w : listed.value()) listed_ids.push_back(w.id);
  EXPECT_EQ(listed_ids, (std::vector<std::int64_t>{fifth.value(), fourth.value()}));
  Result<StoreSettings> settings = store->Settings();
  ASSERT_TRUE(settings.ok());
  EXPECT_TRUE(settings->foreign_keys);  // on again after the deletes
  EXPECT_EQ(store->GetTrial(s, 0)->worker_id, ids[0]);
}

// A worker that says it leaves is listed as left; any later call of it
// means it runs after all.
TEST_F(StoreTest, LeftWorkerIsListedAsLeftUntilItCallsAgain) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  MustCreate(*store, 2);
  const std::int64_t w = MustRegister(*store, "w");
  ASSERT_EQ(MustClaim(*store, w, 1, 1000, 1100).size(), 1u);
  ASSERT_TRUE(store->Leave(w, 1200).ok());
  auto left_ms = [&] {
    Result<std::vector<WorkerRecord>> r = store->ListWorkers(10);
    EXPECT_TRUE(r.ok());
    return r.ok() && r->size() == 1 ? r->front().left_ms : -1;
  };
  EXPECT_EQ(left_ms(), 1200);  // it held a lease: its row stays
  ASSERT_TRUE(store->Heartbeat(w, {}, 1000, 1300).ok());
  EXPECT_EQ(left_ms(), 0);
  EXPECT_EQ(store->Leave(w + 1, 1400).code(), Status::Code::kNotFound);
}

// An export reads chunks bounded by bytes, not only by lines: a line of
// megabytes (a result stored before its node count was checked) comes out
// whole and in order with the others.
TEST_F(StoreTest, ExportChunksAreBoundedByBytesAndLongLinesComeOutWhole) {
  auto store = OpenStore();
  ASSERT_TRUE(store);
  const std::int64_t s = MustCreate(*store, 6);
  const std::int64_t w = MustRegister(*store, "w");
  ASSERT_EQ(MustClaim(*store, w, 6, 1000, 0).size(), 6u);
  std::vector<TrialOutcome> outcomes;
  for (int i = 0; i < 6; ++i) outcomes.push_back(OutcomeFor(s, i));
  const std::string big = std::string(3 << 20, '7') + "\n";
  outcomes[1].csv_line = big;
  outcomes[4].csv_line = big;
  ASSERT_EQ(MustReport(*store, w, outcomes, 10).size(), 6u);
  std::vector<std::string> lines;
  ASSERT_TRUE(store->ForEachCsvLine(s, [&](const std::string& l) {
                     lines.push_back(l);
                     return true;
                   }).ok());
  ASSERT_EQ(lines.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(lines[i] == outcomes[i].csv_line) << "line " << i;
}

}  // namespace
}  // namespace vigil
