# The rig: its configuration (devices, stage, load cells, robot model, geometry and the simulated
# world, read once: rig_config.hpp; moved to a command line's URIs: device_uris.hpp), its
# devices opened from it (real ones by URI, or the in-process simulator: rig_factory.hpp), the
# opener of devices named by URI alone (device_opener.hpp), the Rig the procedures borrow, and
# the rig clock's waits. The only room outside app/ and tests/ that knows the simulator exists.
file(GLOB PALP_RIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_rig ${PALP_RIG_SOURCES})
add_library(palp::rig ALIAS palp_rig)
target_include_directories(palp_rig PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_rig PUBLIC palp::core palp::config palp::devices palp::devices_factory
                      palp::devices_operator_io
                      PRIVATE palp::devices_sim palp::config_reader palp_warnings fmt::fmt)
