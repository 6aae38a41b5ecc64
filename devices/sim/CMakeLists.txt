# The physics simulator (world, stages, robot, phantom, load cells) and its emulated devices
# (GRBL and load-cell ports, in process or over loopback TCP). Speaks the drivers' protocols.
file(GLOB PALP_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_devices_sim ${PALP_SIM_SOURCES})
add_library(palp::devices_sim ALIAS palp_devices_sim)
target_include_directories(palp_devices_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_devices_sim PUBLIC palp::devices palp::devices_grbl palp::devices_operator_io palp::config
                      tomlplusplus::tomlplusplus
                      PRIVATE palp::config_reader palp_warnings fmt::fmt)
