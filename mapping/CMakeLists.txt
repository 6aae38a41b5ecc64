# Scan planner and session (probe cycle), stiffness grid, spline interpolation,
# heatmap rendering (OpenCV), peak detection, adaptive sampling.
file(GLOB PALP_MAPPING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_mapping ${PALP_MAPPING_SOURCES})
add_library(palp::mapping ALIAS palp_mapping)
target_include_directories(palp_mapping PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_mapping PUBLIC palp::devices palp::storage palp_opencv
                      tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
                      PRIVATE palp_warnings fmt::fmt)
