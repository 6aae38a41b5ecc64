# Opens a rig's devices by URI as capabilities: the one place that picks a driver family, so
# it sits above the families (grbl) and the base, and below everything that opens a rig.
file(GLOB PALP_DEVICES_FACTORY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_devices_factory ${PALP_DEVICES_FACTORY_SOURCES})
add_library(palp::devices_factory ALIAS palp_devices_factory)
target_include_directories(palp_devices_factory PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_devices_factory PUBLIC palp::devices PRIVATE palp::devices_grbl palp_warnings)
