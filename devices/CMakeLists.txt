# Drivers behind capability interfaces (GRBL stage, actuation unit, load-cell board) over
# byte transports (Boost.Asio serial and TCP). The physics simulator is its own target in sim/;
# the strict TOML reader it shares with the scan config is its own target in config/.
file(GLOB PALP_DEVICES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_devices ${PALP_DEVICES_SOURCES})
add_library(palp::devices ALIAS palp_devices)
target_include_directories(palp_devices PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_devices PUBLIC palp::core Boost::headers Threads::Threads
                      PRIVATE palp_warnings fmt::fmt)

add_subdirectory(config)
add_subdirectory(operator_io)
add_subdirectory(sim)
