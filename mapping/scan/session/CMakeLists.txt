# scan/session: the life of a scan on the rig: record or resume, the strategies' loops,
# pause, stop and hold, what is committed when.
file(GLOB PALP_SCAN_SESSION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_scan_session ${PALP_SCAN_SESSION_SOURCES})
add_library(palp::scan_session ALIAS palp_scan_session)
target_include_directories(palp_scan_session PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_scan_session PUBLIC palp::scan_maps palp::scan_plan palp::scan_probe palp::storage
                      PRIVATE palp_warnings fmt::fmt)
