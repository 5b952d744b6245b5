# vigil_db: vigild's experiment queue and results in SQLite. Only the server
# links it; SQLite stays a private detail behind ExperimentStore.
add_library(vigil_db
  experiment_store.cc
  lease_queue.cc
  store_reads.cc
  migrations.cc
  sqlite_status.cc
)
target_link_libraries(vigil_db PUBLIC vigil_core PRIVATE SQLite::SQLite3)

if(VIGIL_BUILD_TESTS)
  # Real SQLite files in a temporary folder; the test also opens the files
  # directly to inject faults, hence its own link to SQLite.
  add_executable(db_tests experiment_store_test.cc)
  target_link_libraries(db_tests PRIVATE vigil_db SQLite::SQLite3 GTest::gtest_main)
  gtest_discover_tests(db_tests DISCOVERY_TIMEOUT 60)
endif()
