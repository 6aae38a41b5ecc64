# The devices' base: capability interfaces and Robot over them, the load-cell board's driver,
# byte transports (Boost.Asio serial and TCP) and the rig lock. Above it, each its own target:
# the GRBL family in grbl/, the operator in the loop in operator_io/, the factory that opens a
# rig by URI in factory/, the physics simulator in sim/; the strict TOML reader the simulator
# shares with the scan config in config/.
file(GLOB PALP_DEVICES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_devices ${PALP_DEVICES_SOURCES})
add_library(palp::devices ALIAS palp_devices)
target_include_directories(palp_devices PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_devices PUBLIC palp::core Boost::headers Threads::Threads
                      PRIVATE palp_warnings fmt::fmt)

add_subdirectory(config)
add_subdirectory(grbl)
add_subdirectory(operator_io)
add_subdirectory(factory)
add_subdirectory(sim)
