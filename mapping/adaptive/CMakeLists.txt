# Adaptive sampling: Gaussian process, marginal-likelihood fit, acquisition, planner. Eigen and
# the field layer only.
file(GLOB PALP_ADAPTIVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_adaptive ${PALP_ADAPTIVE_SOURCES})
add_library(palp::adaptive ALIAS palp_adaptive)
target_include_directories(palp_adaptive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_adaptive PUBLIC palp::field PRIVATE palp_warnings fmt::fmt NLopt::nlopt)
