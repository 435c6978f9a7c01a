# press-hmi-bridge: DDS <-> web HMI (civetweb for HTTP and WebSocket, cJSON for JSON). The page
# lives in web/ (uPlot from the npm registry, installed by .ci/install-deps into web/node_modules).
# Debian's civetweb CMake package config needs the separate civetweb binary package, so the
# library is linked by name.
find_library(CIVETWEB_LIB civetweb REQUIRED)
find_path(CIVETWEB_INCLUDE civetweb.h REQUIRED)
find_package(Threads REQUIRED)

# Everything but main(), so that tests can link the bridge's pieces.
add_library(bridge_core STATIC
  src/bridge_json.c src/bridge_dds.c src/bridge_stream.c src/bridge_http.c)
target_include_directories(bridge_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${CIVETWEB_INCLUDE})
target_link_libraries(bridge_core PUBLIC press_dds pressmodel PkgConfig::CJSON ${CIVETWEB_LIB}
  Threads::Threads m)

# The login (tokens and roles) of the HTTP side.
target_sources(bridge_core PRIVATE src/bridge_auth.c)

add_executable(press-hmi-bridge src/bridge_main.c)
target_link_libraries(press-hmi-bridge PRIVATE bridge_core)
target_compile_definitions(press-hmi-bridge PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
