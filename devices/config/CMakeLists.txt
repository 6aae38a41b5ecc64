# Strict reading of TOML tables for every configuration file (the scan config, the
# simulator's world): unknown keys rejected, types and ranges checked, errors naming the
# full dotted key. Below the simulator and the scan so that both read through it.
file(GLOB PALP_CONFIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_config ${PALP_CONFIG_SOURCES})
add_library(palp::config ALIAS palp_config)
target_include_directories(palp_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_config PUBLIC palp::core tomlplusplus::tomlplusplus
                      PRIVATE palp_warnings fmt::fmt)
