# scan/plan: the grid, the probe sequences (raster, adaptive), the probing configuration and
# the estimates of rig time, before anything moves.
file(GLOB PALP_SCAN_PLAN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_scan_plan ${PALP_SCAN_PLAN_SOURCES})
add_library(palp::scan_plan ALIAS palp_scan_plan)
target_include_directories(palp_scan_plan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_scan_plan PUBLIC palp::scan_probe palp::adaptive palp::storage
                      PRIVATE palp_warnings fmt::fmt)
