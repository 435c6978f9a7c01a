# press-hmi-bridge: DDS <-> web HMI (civetweb for HTTP and WebSocket, cJSON for JSON). The page
# lives in web/ (uPlot from the npm registry, installed by .ci/install-deps into web/node_modules).
# Debian's civetweb CMake package config needs the separate civetweb binary package, so the
# library is linked by name.
find_library(CIVETWEB_LIB civetweb REQUIRED)
find_path(CIVETWEB_INCLUDE civetweb.h REQUIRED)
find_package(Threads REQUIRED)

# Everything but main(), so that tests can link the bridge's pieces.
add_library(bridge_core STATIC
  src/bridge_json.c src/bridge_dds.c src/bridge_stream.c src/bridge_http.c
  src/bridge_guard.c src/bridge_conn.c src/bridge_ws.c
  src/bridge_wait.c src/bridge_foxglove.c)
target_include_directories(bridge_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${CIVETWEB_INCLUDE})
target_link_libraries(bridge_core PUBLIC press_dds pressmodel PkgConfig::CJSON ${CIVETWEB_LIB}
  Threads::Threads m)

# The login (tokens and roles) of the HTTP side.
target_sources(bridge_core PRIVATE src/bridge_auth.c)

# civetweb's TLS with OpenSSL 3 (src/bridge_tls_compat.c says why): a libssl.so of our own, in a
# folder of its own, that adds the one function civetweb 1.15 looks up and OpenSSL 3 no longer
# exports, and depends on the real libssl.so.3 for the rest. Linked without --as-needed, since
# the bridge calls nothing in it: it must be loaded before civetweb's dlopen("libssl.so").
find_package(OpenSSL 3 REQUIRED COMPONENTS SSL)
add_library(bridge_tls_compat SHARED src/bridge_tls_compat.c)
target_link_libraries(bridge_tls_compat PRIVATE OpenSSL::SSL)
# The WebSocket reader reads TLS connections through civetweb's OpenSSL sessions (src/bridge_tls.c).
target_sources(bridge_core PRIVATE src/bridge_tls.c)
target_link_libraries(bridge_core PUBLIC OpenSSL::SSL)
set_target_properties(bridge_tls_compat PROPERTIES OUTPUT_NAME ssl NO_SONAME ON
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/tls-compat)
target_link_options(bridge_tls_compat PRIVATE -Wl,-soname,libssl.so)

add_executable(press-hmi-bridge src/bridge_main.c)
target_link_libraries(press-hmi-bridge PRIVATE bridge_core
  -Wl,--push-state,--no-as-needed bridge_tls_compat -Wl,--pop-state)
target_compile_definitions(press-hmi-bridge PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
