#The neutral SQL seam the repositories talk through(a connection, its statements, a
#transaction), the storage errors, and the open options every backend honours.
file(GLOB PALP_STORAGE_SQL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_storage_sql ${PALP_STORAGE_SQL_SOURCES})
add_library(palp::storage_sql ALIAS palp_storage_sql)
target_include_directories(palp_storage_sql PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_storage_sql PRIVATE palp_warnings fmt::fmt)
