# The GRBL 1.1 family: the host protocol (line classification, reports, settings, codes), the
# link that speaks it (bytes, character counting, '?' while waiting, the connect handshake),
# the controller over the link (motion, holds, halts, the emergency stop) and the stage and
# actuation unit built on it.
file(GLOB PALP_DEVICES_GRBL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_devices_grbl ${PALP_DEVICES_GRBL_SOURCES})
add_library(palp::devices_grbl ALIAS palp_devices_grbl)
target_include_directories(palp_devices_grbl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_devices_grbl PUBLIC palp::devices PRIVATE palp_warnings fmt::fmt)
