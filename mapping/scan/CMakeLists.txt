# The scan, split by what it does; each sub-room one target, dependencies one way:
#   (this folder) config  the scan's own tables on top of the rig's
#   probe/                probe cycle, surface registration, sliding, stage track, hold watch
#   plan/                 planners, sequences, estimates
#   maps/                 stored scan to map files, bins, export
#   session/              one lifecycle, the strategies' loops
file(GLOB PALP_SCAN_CONFIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_scan_config ${PALP_SCAN_CONFIG_SOURCES})
add_library(palp::scan_config ALIAS palp_scan_config)
target_include_directories(palp_scan_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_scan_config PUBLIC palp::rig palp::adaptive palp::core palp::devices palp::config
                      nlohmann_json::nlohmann_json
                      PRIVATE palp::config_reader palp_warnings fmt::fmt)

add_subdirectory(probe)
add_subdirectory(plan)
add_subdirectory(maps)
add_subdirectory(session)

# Everything a user of the scan needs, as one name.
add_library(palp_scan INTERFACE)
add_library(palp::scan ALIAS palp_scan)
target_link_libraries(palp_scan INTERFACE palp::scan_session palp::scan_maps palp::scan_plan palp::scan_probe
                      palp::scan_config palp::rig)
