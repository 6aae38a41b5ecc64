# The configuration files' common ground: key lists (one per TOML table: name, type, unit,
# range, default, doc; key_list.hpp), the one entry point parse_toml (document.hpp) and the
# strict table reader over toml++ (reader/: on the include path of palp::config_reader only,
# linked privately by the rooms that read configuration, so that no public header of theirs
# shows toml++). Below the simulator and the scan so that both read through it.
file(GLOB PALP_CONFIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_config ${PALP_CONFIG_SOURCES})
add_library(palp::config ALIAS palp_config)
target_include_directories(palp_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/reader)
target_link_libraries(palp_config PUBLIC palp::core PRIVATE tomlplusplus::tomlplusplus palp_warnings fmt::fmt)

add_library(palp_config_reader INTERFACE)
add_library(palp::config_reader ALIAS palp_config_reader)
target_include_directories(palp_config_reader INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/reader)
target_link_libraries(palp_config_reader INTERFACE palp::config tomlplusplus::tomlplusplus)
