# Map making from a grid of stiffness values: OpenCV and core only.
file(GLOB PALP_FIELD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_field ${PALP_FIELD_SOURCES})
add_library(palp::field ALIAS palp_field)
target_include_directories(palp_field PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_field PUBLIC palp::core palp_opencv nlohmann_json::nlohmann_json PRIVATE palp_warnings fmt::fmt
                      Boost::headers)
