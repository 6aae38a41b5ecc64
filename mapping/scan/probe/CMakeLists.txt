# scan/probe: what the tip does at the sample: the probe cycle, the surface registration's
# contact searches, the sliding segment on the stage's track, feed-hold watching.
file(GLOB PALP_SCAN_PROBE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_scan_probe ${PALP_SCAN_PROBE_SOURCES})
add_library(palp::scan_probe ALIAS palp_scan_probe)
target_include_directories(palp_scan_probe PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_scan_probe PUBLIC palp::scan_config palp::rig palp::field palp::storage palp::devices
                      PRIVATE palp_warnings fmt::fmt)
