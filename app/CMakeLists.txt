# The palpate command-line program. Each subcommand family lives in its own cmd_*.cpp.
file(GLOB PALP_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER PALP_APP_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
add_library(palp_app ${PALP_APP_SOURCES})
add_library(palp::app ALIAS palp_app)
target_include_directories(palp_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(palp_app PUBLIC PALP_VERSION="${PROJECT_VERSION}")
target_link_libraries(palp_app PUBLIC palp::scan palp::console palp::devices_grbl CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
                      PRIVATE palp_warnings)
add_executable(palpate ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp)
target_link_libraries(palpate PRIVATE palp::app palp_warnings)
