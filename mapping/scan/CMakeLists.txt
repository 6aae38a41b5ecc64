# The scan: strict config, planners, probe cycle, sessions, rig assembly, strategy comparison.
# On top of the devices (and their simulator), storage, and the map-making rooms.
file(GLOB PALP_SCAN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_scan ${PALP_SCAN_SOURCES})
add_library(palp::scan ALIAS palp_scan)
target_include_directories(palp_scan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# palp::devices_sim is still PUBLIC for rig_factory.hpp (OpenedRig holds the Simulator) until
# rig_factory moves into the rig room; toml++ is private (palp::config_reader).
target_link_libraries(palp_scan PUBLIC palp::adaptive palp::field palp::devices palp::rig palp::devices_sim
                      palp::storage palp::config nlohmann_json::nlohmann_json
                      PRIVATE palp::config_reader palp_warnings fmt::fmt)
