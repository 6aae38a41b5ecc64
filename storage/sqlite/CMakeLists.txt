#The SQLite backend : a scan database file(its safe opening, WAL, migrations), behind the
#neutral seam of storage / sql.
file(GLOB PALP_STORAGE_SQLITE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_storage_sqlite ${PALP_STORAGE_SQLITE_SOURCES})
add_library(palp::storage_sqlite ALIAS palp_storage_sqlite)
target_include_directories(palp_storage_sqlite PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palp_storage_sqlite PUBLIC palp_storage_sql SQLiteCpp SQLite::SQLite3
                      PRIVATE palp_warnings fmt::fmt)
