# The PostgreSQL backend: a lab's scan database on a server, through libpq, behind the neutral
# seam of storage/sql. (libpq rather than libpqxx 6.4: the seam binds a statement's parameters
# one by one at run time, NULLs included, and reads SQLSTATEs, which libpq gives directly.)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
file(GLOB PALP_STORAGE_PG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_storage_pg ${PALP_STORAGE_PG_SOURCES})
add_library(palp::storage_pg ALIAS palp_storage_pg)
target_include_directories(palp_storage_pg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_storage_pg PUBLIC palp_storage_sql PRIVATE PkgConfig::LIBPQ palp_warnings fmt::fmt)
