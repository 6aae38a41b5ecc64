# The operator console behind `palpate serve`: an HTTP and WebSocket server (Boost.Beast) over
# the scan engine, with the page's files compiled in (no file is served from disk).
file(GLOB PALP_CONSOLE_ASSETS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/assets/*)
set(PALP_CONSOLE_ASSETS_CPP ${CMAKE_CURRENT_BINARY_DIR}/console_assets.cpp)
string(REPLACE ";" "|" PALP_CONSOLE_ASSET_LIST "${PALP_CONSOLE_ASSETS}")
add_custom_command(
  OUTPUT ${PALP_CONSOLE_ASSETS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${PALP_CONSOLE_ASSETS_CPP} "-DASSETS=${PALP_CONSOLE_ASSET_LIST}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${PALP_CONSOLE_ASSETS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the console's page files"
  VERBATIM)

file(GLOB PALP_CONSOLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(palp_console ${PALP_CONSOLE_SOURCES} ${PALP_CONSOLE_ASSETS_CPP})
add_library(palp::console ALIAS palp_console)
target_include_directories(palp_console PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(palp_console PUBLIC palp::scan palp::procedures nlohmann_json::nlohmann_json
                      PRIVATE Boost::headers Threads::Threads fmt::fmt palp_warnings)
