# compare: runs the strategies on the same simulated phantom through the scan's lifecycle and
# scores their maps against the phantom's truth (the one room besides rig that reads it).
file(GLOB PALP_COMPARE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_compare ${PALP_COMPARE_SOURCES})
add_library(palp::compare ALIAS palp_compare)
target_include_directories(palp_compare PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_compare PUBLIC palp::scan_session palp::procedures palp::rig
                      PRIVATE palp::devices_sim palp::config palp::config_reader palp_warnings fmt::fmt)
