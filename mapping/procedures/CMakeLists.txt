# The rig procedures: kinematic and load-cell calibration, sample registration, validation of
# the force sensing (Experiment I), and their database records.
file(GLOB PALP_PROCEDURES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_procedures ${PALP_PROCEDURES_SOURCES})
add_library(palp::procedures ALIAS palp_procedures)
target_include_directories(palp_procedures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_procedures PUBLIC palp::scan_session palp::rig palp::storage nlohmann_json::nlohmann_json
                      PRIVATE palp::config palp_warnings fmt::fmt)
