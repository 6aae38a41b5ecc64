# The operator in the loop, as devices: the interfaces of what an operator does for a
# procedure (hang weights on the tip or a backbone, sight a mark, read an angle), their
# terminal implementations, and the pulley rig that hangs the weights on command instead.
file(GLOB PALP_OPERATOR_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_devices_operator_io ${PALP_OPERATOR_IO_SOURCES})
add_library(palp::devices_operator_io ALIAS palp_devices_operator_io)
target_include_directories(palp_devices_operator_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_devices_operator_io PUBLIC palp::devices PRIVATE palp_warnings fmt::fmt)
