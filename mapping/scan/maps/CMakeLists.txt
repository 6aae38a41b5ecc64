# scan/maps: a stored scan to its map files (stiffness, posterior, sliding bins) and exports.
file(GLOB PALP_SCAN_MAPS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_scan_maps ${PALP_SCAN_MAPS_SOURCES})
add_library(palp::scan_maps ALIAS palp_scan_maps)
target_include_directories(palp_scan_maps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_scan_maps PUBLIC palp::scan_plan palp::field palp::adaptive palp::storage
                      PRIVATE palp_warnings fmt::fmt)
