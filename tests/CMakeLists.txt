# Test suites mirror the module folders; each folder is one GoogleTest executable.
# tests/app holds the end-to-end tests that drive the palpate program on simulated devices.
find_package(GTest REQUIRED)
include(GoogleTest)

# Test doubles and helpers shared by the suites (a scripted transport, fakes of the device
# capabilities, scratch folders, matrix comparison, simulator ground truth).
file(GLOB support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(palp_test_support STATIC ${support_sources})
target_include_directories(palp_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(palp_test_support PUBLIC palp::devices Eigen3::Eigen GTest::gtest GTest::gmock
                      PRIVATE palp_warnings)
target_compile_definitions(palp_test_support PUBLIC
  PALP_FIXTURES_DIR="${PROJECT_SOURCE_DIR}/fixtures"
  PALP_TESTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  PALP_PALPATE_EXE="$<TARGET_FILE:palpate>")

# The throwaway PostgreSQL 15 cluster of the suites that also run on PostgreSQL: started once
# before the first of their tests and stopped after the last (and by its watchdog when ctest is
# interrupted). The tests find it through PALP_TEST_PG_STATE (tests/support/pg_test_server.hpp).
set(PALP_PG_STATE ${CMAKE_BINARY_DIR}/pg_cluster)
add_test(NAME pg_cluster_start COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/support/pg_cluster.sh start ${PALP_PG_STATE})
add_test(NAME pg_cluster_stop COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/support/pg_cluster.sh stop ${PALP_PG_STATE})
set_tests_properties(pg_cluster_start PROPERTIES FIXTURES_SETUP pg_cluster TIMEOUT 120)
set_tests_properties(pg_cluster_stop PROPERTIES FIXTURES_CLEANUP pg_cluster TIMEOUT 60)
set(PALP_PG_SUITES palp_storage_tests palp_app_tests palp_console_tests)
# The watchdog that stops a cluster whose starter ended (ctest interrupted).
add_test(NAME pg_cluster_watchdog COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/support/pg_cluster_watchdog_test.sh)
set_tests_properties(pg_cluster_watchdog PROPERTIES TIMEOUT 120)

function(palp_add_suite name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} palp_test_support GTest::gtest_main palp_warnings)
  if(name IN_LIST PALP_PG_SUITES)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED pg_cluster
                         ENVIRONMENT PALP_TEST_PG_STATE=${PALP_PG_STATE})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endfunction()

if(PALP_BUILD_TESTS)
  palp_add_suite(palp_core_tests core palp::core)
  palp_add_suite(palp_devices_tests devices palp::devices palp::devices_grbl)
  palp_add_suite(palp_sim_tests devices/sim palp::devices_sim palp::devices_factory palp::config_reader)
  palp_add_suite(palp_storage_tests storage palp::storage palp::storage_sqlite palp::storage_pg)
  palp_add_suite(palp_field_tests mapping/field palp::field)
  palp_add_suite(palp_adaptive_tests mapping/adaptive palp::adaptive)
  palp_add_suite(palp_rig_tests mapping/rig palp::rig palp::devices_sim palp::config_reader)
  palp_add_suite(palp_scan_tests mapping/scan palp::scan palp::procedures palp::compare palp::devices_sim palp::config)
  palp_add_suite(palp_console_tests console palp::console palp::storage_pg Boost::headers)
  if(TARGET palp_console_tests)
    add_dependencies(palp_console_tests palpate)
  endif()
  palp_add_suite(palp_app_tests app palp::cli palp::storage_sqlite palp::storage_pg)
  if(TARGET palp_app_tests)
    add_dependencies(palp_app_tests palpate)
  endif()
endif()

if(PALP_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(bench_sources)
    add_executable(palp_bench ${bench_sources})
    target_link_libraries(palp_bench PRIVATE palp::cli palp::storage_pg palp_test_support benchmark::benchmark_main palp_warnings)
    target_compile_definitions(palp_bench PRIVATE PALP_FIXTURES_DIR="${PROJECT_SOURCE_DIR}/fixtures")
    target_include_directories(palp_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  endif()
endif()

# libFuzzer targets: one executable per tests/fuzz/fuzz_*.cpp (clang only).
if(PALP_FUZZ)
  add_custom_target(fuzz_targets)
  file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_*.cpp)
  foreach(src ${fuzz_sources})
    get_filename_component(fuzz_name ${src} NAME_WE)
    add_executable(${fuzz_name} ${src})
    target_compile_options(${fuzz_name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${fuzz_name} PRIVATE -fsanitize=fuzzer,address,undefined)
    # Each target links the library it parses with: the line parsers the devices, the scan
    # configuration the scan.
    if(fuzz_name STREQUAL "fuzz_scan_config")
      target_link_libraries(${fuzz_name} PRIVATE palp::scan)
    else()
      target_link_libraries(${fuzz_name} PRIVATE palp::devices_grbl palp::devices)
    endif()
    add_dependencies(fuzz_targets ${fuzz_name})
  endforeach()
endif()

# docs/configuration-reference.md is generated from the key lists: the test fails when the
# committed file and the generated text differ (and says how to regenerate it).
add_executable(palp_config_reference ${CMAKE_CURRENT_SOURCE_DIR}/config_reference/print_config_reference.cpp)
target_link_libraries(palp_config_reference PRIVATE palp::scan palp_warnings)
add_test(NAME config_reference COMMAND palp_config_reference --check ${PROJECT_SOURCE_DIR}/docs/configuration-reference.md)

# The include graph follows the layering (core <- devices <- devices/sim; storage;
# field <- adaptive <- scan <- app); the check itself is tested on synthetic trees.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME layering COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.py ${PROJECT_SOURCE_DIR})
  add_test(NAME layering_check_fails_on_violations COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layering/test_check_layers.py)
endif()

# The operator console in headless Chromium (Selenium), with the Debian packages run.sh installs.
if(PALP_BUILD_TESTS AND EXISTS /usr/bin/python3)
  add_test(NAME console_browser
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/console/browser_test.py $<TARGET_FILE:palpate>
                   ${PROJECT_SOURCE_DIR}/fixtures/test_kill_resume.toml ${CMAKE_BINARY_DIR}/console.png)
  set_tests_properties(console_browser PROPERTIES TIMEOUT 300)
  # A page of another origin (another port of 127.0.0.1) tries to start a scan and to listen.
  add_test(NAME console_browser_cross_origin
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/console/browser_cross_origin_test.py
                   $<TARGET_FILE:palpate> ${PROJECT_SOURCE_DIR}/fixtures/test_one_ball.toml)
  set_tests_properties(console_browser_cross_origin PROPERTIES TIMEOUT 300)
  # Two rigs' scans in one PostgreSQL schema of the test cluster, one still running in another process.
  add_test(NAME console_browser_rigs
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/console/browser_rigs_test.py $<TARGET_FILE:palpate>
                   ${PROJECT_SOURCE_DIR}/fixtures/test_kill_resume.toml ${CMAKE_BINARY_DIR}/console_rigs.png)
  set_tests_properties(console_browser_rigs PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED pg_cluster
                       ENVIRONMENT PALP_TEST_PG_STATE=${PALP_PG_STATE})
endif()
