# Kinematics, statics, intrinsic force sensing, screw analysis. Eigen only, no I/O.
file(GLOB PALP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_core ${PALP_CORE_SOURCES})
add_library(palp::core ALIAS palp_core)
target_include_directories(palp_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_core PUBLIC Eigen3::Eigen PRIVATE palp_warnings)
