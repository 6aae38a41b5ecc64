#The scan database : the neutral SQL seam(sql /), its backends beside it(sqlite /, postgres /),
#and here the repositories, which talk SQL only through the seam, the run lock, and
#Database::open, which picks the backend for a path or a URI.
add_subdirectory(sql)
add_subdirectory(sqlite)
add_subdirectory(postgres)

file(GLOB PALP_STORAGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_storage ${PALP_STORAGE_SOURCES})
add_library(palp::storage ALIAS palp_storage)
target_include_directories(palp_storage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_storage PUBLIC palp_storage_sql PRIVATE palp_storage_sqlite palp_storage_pg palp_warnings fmt::fmt)
