# The web HMI (press-hmi-bridge and hmi-bridge/web).
#   test_bridge_json   cmocka: the bridge's JSON formats and input checks (pure functions)
#   hmi_protocol       node --test: HTTP/WebSocket protocol against the real bridge and a fake
#                      runtime (tests/hmi/fake_runtime.c), bad input included
#   hmi_page           headless Chromium (playwright-core): the page against the bridge and the
#                      fake runtime: two browsers, buttons, upload result, reconnect
#   hmi_e2e_browser    headless Chromium against the real cell (press-plant, press-runtime,
#                      press-hmi-bridge); skipped (77) while those programs are not built
# The browser tests need Debian's chromium and hmi-bridge/web/node_modules (.ci/install-deps).
find_program(NODE_EXE node)

add_executable(fake_runtime ${CMAKE_CURRENT_SOURCE_DIR}/hmi/fake_runtime.c)
target_link_libraries(fake_runtime PRIVATE press_dds PkgConfig::CJSON m)
add_executable(stall_client ${CMAKE_CURRENT_SOURCE_DIR}/hmi/stall_client.c)

press_unit_test(test_bridge_json test_bridge_json.c)
target_link_libraries(test_bridge_json PRIVATE bridge_core)

if(NODE_EXE)
  set(HMI_TEST_ENV
    "BRIDGE_BIN=$<TARGET_FILE:press-hmi-bridge>"
    "FAKE_BIN=$<TARGET_FILE:fake_runtime>"
    "STALL_BIN=$<TARGET_FILE:stall_client>"
    "PRESS_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
    "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR}"
    "HMI_ARTIFACTS=${CMAKE_BINARY_DIR}/artifacts")
  add_test(NAME hmi_protocol
    COMMAND ${NODE_EXE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/hmi/protocol.test.js)
  add_test(NAME hmi_page
    COMMAND ${NODE_EXE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/hmi/page.test.js)
  add_test(NAME hmi_e2e_browser COMMAND ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/hmi/e2e.js)
  # The login (--auth-tokens): viewer and operator pages (issue 18).
  add_test(NAME hmi_login
    COMMAND ${NODE_EXE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/hmi/login.test.js)
  set_tests_properties(hmi_login PROPERTIES ENVIRONMENT "${HMI_TEST_ENV}" TIMEOUT 120
                       RESOURCE_LOCK hmi_browser)
  set_tests_properties(hmi_protocol hmi_page hmi_e2e_browser PROPERTIES
    ENVIRONMENT "${HMI_TEST_ENV}" TIMEOUT 120)
  set_tests_properties(hmi_e2e_browser PROPERTIES SKIP_RETURN_CODE 77)
  # Each browser test starts Chromium (heavy on 2 cores): never two at once.
  set_tests_properties(hmi_page hmi_e2e_browser PROPERTIES RESOURCE_LOCK hmi_browser)
endif()
