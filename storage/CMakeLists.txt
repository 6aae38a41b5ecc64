# SQLite schema, migrations, and the scan/sample repository.
file(GLOB PALP_STORAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_storage ${PALP_STORAGE_SOURCES})
add_library(palp::storage ALIAS palp_storage)
target_include_directories(palp_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_storage PUBLIC SQLiteCpp SQLite::SQLite3 PRIVATE palp_warnings fmt::fmt)
