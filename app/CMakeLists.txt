# The palpate program: main.cpp over the command line (app/cli, palp_cli), one cmd_*.cpp per
# command group and the plumbing they share beside them.
file(GLOB PALP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_library(palp_cli ${PALP_CLI_SOURCES})
add_library(palp::cli ALIAS palp_cli)
target_include_directories(palp_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_compile_definitions(palp_cli PUBLIC PALP_VERSION="${PROJECT_VERSION}")
target_link_libraries(palp_cli PUBLIC palp::scan palp::procedures palp::compare palp::console palp::devices_grbl palp::devices_sim
                      CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
                      PRIVATE palp_warnings)
add_executable(palpate ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(palpate PRIVATE palp::cli palp_warnings)
