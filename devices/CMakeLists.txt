# Transports (Boost.Asio serial/TCP), drivers (GRBL stage, actuators, load cells),
# and the physics simulator with its simulated device servers.
file(GLOB PALP_DEVICES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_devices ${PALP_DEVICES_SOURCES})
add_library(palp::devices ALIAS palp_devices)
target_include_directories(palp_devices PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_devices PUBLIC palp::core Boost::headers Threads::Threads tomlplusplus::tomlplusplus
                      PRIVATE palp_warnings fmt::fmt)
