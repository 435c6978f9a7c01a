# The web HMI (press-hmi-bridge and hmi-bridge/web).
#   test_bridge_json   cmocka: the bridge's JSON formats and input checks (pure functions)
#   hmi_protocol       node --test: HTTP/WebSocket protocol against the real bridge and a fake
#                      runtime (tests/hmi/fake_runtime.c), bad input included
#   hmi_page           headless Chromium (playwright-core): the page against the bridge and the
#                      fake runtime: two browsers, buttons, upload result, reconnect
#   hmi_operator       headless Chromium at 1366x768: readouts, layout, 44 px buttons, stale values
#   hmi_rebind         headless Chromium at a DNS-rebound name (--host-resolver-rules): refused
#   hmi_foxglove       node --test: the Foxglove WebSocket protocol (@foxglove/ws-protocol's
#                      client) against the real bridge and the fake runtime
#   hmi_presses        node --test: one bridge serving two presses (two fake runtimes)
#   hmi_presses_cell   headless Chromium on `press-cell --presses 2 --live --hmi`: the page
#                      selects each press, 3 strokes each from it, each its own summary
#   hmi_e2e_browser    headless Chromium against the real cell (press-plant, press-runtime,
#                      press-hmi-bridge); skipped (77) while those programs are not built
#   hmi_live_cell      headless Chromium on `press-cell --live --hmi`: E-stop, reset and start
#                      from the page with the cell up (77 likewise)
#   hmi_soak           (label soak, not in `make test`; `make soak`): the live cell for
#                      SOAK_MINUTES (30) with the page, 3 DDS readers, uploads and commands
# The browser tests need Debian's chromium and hmi-bridge/web/node_modules (.ci/install-deps).
find_program(NODE_EXE node)

add_executable(fake_runtime ${CMAKE_CURRENT_SOURCE_DIR}/hmi/fake_runtime.c)
target_link_libraries(fake_runtime PRIVATE press_dds pressmodel PkgConfig::CJSON m)
add_executable(stall_client ${CMAKE_CURRENT_SOURCE_DIR}/hmi/stall_client.c
               ${CMAKE_CURRENT_SOURCE_DIR}/hmi/ws_client.c)
add_executable(slow_client ${CMAKE_CURRENT_SOURCE_DIR}/hmi/slow_client.c
               ${CMAKE_CURRENT_SOURCE_DIR}/hmi/ws_client.c)
target_link_libraries(slow_client PRIVATE PkgConfig::CJSON)

press_unit_test(test_bridge_json test_bridge_json.c)
target_link_libraries(test_bridge_json PRIVATE bridge_core)

if(NODE_EXE)
  set(HMI_TEST_ENV
    "BRIDGE_BIN=$<TARGET_FILE:press-hmi-bridge>"
    "FAKE_BIN=$<TARGET_FILE:fake_runtime>"
    "STALL_BIN=$<TARGET_FILE:stall_client>"
    "SLOW_BIN=$<TARGET_FILE:slow_client>"
    "PRESS_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
    "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR}"
    "HMI_ARTIFACTS=${CMAKE_BINARY_DIR}/artifacts")
  add_test(NAME hmi_protocol
    COMMAND ${NODE_EXE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/hmi/protocol.test.js)
  add_test(NAME hmi_page
    COMMAND ${NODE_EXE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/hmi/page.test.js)
  add_test(NAME hmi_operator
    COMMAND ${NODE_EXE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/hmi/operator.test.js)
  add_test(NAME hmi_rebind
    COMMAND ${NODE_EXE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/hmi/rebind.test.js)
  add_test(NAME hmi_e2e_browser COMMAND ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/hmi/e2e.js)
  # The Foxglove WebSocket protocol with @foxglove/ws-protocol's client (Node 20: WebSocket is
  # behind --experimental-websocket).
  add_test(NAME hmi_foxglove
    COMMAND ${NODE_EXE} --experimental-websocket --test --test-reporter=spec
            ${CMAKE_CURRENT_SOURCE_DIR}/hmi/foxglove.test.js)
  set_tests_properties(hmi_foxglove PROPERTIES ENVIRONMENT "${HMI_TEST_ENV}" TIMEOUT 120)
  # One bridge, two presses (issue 18): ?press=, /ws select, commands to one press only,
  # Foxglove channels of both, against two fake runtimes.
  add_test(NAME hmi_presses
    COMMAND ${NODE_EXE} --experimental-websocket --test --test-reporter=spec
            ${CMAKE_CURRENT_SOURCE_DIR}/hmi/presses.test.js)
  set_tests_properties(hmi_presses PROPERTIES ENVIRONMENT "${HMI_TEST_ENV}" TIMEOUT 120)
  # Two presses in one cell on one page (issue 18): press-cell --presses 2 --live --hmi,
  # Chromium selects each press, commands it, 3 strokes each, each its own summary.
  add_test(NAME hmi_presses_cell COMMAND ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/hmi/presses_cell.js)
  set_tests_properties(hmi_presses_cell PROPERTIES ENVIRONMENT "${HMI_TEST_ENV}" TIMEOUT 400
    SKIP_RETURN_CODE 77 RESOURCE_LOCK hmi_browser)
  # The login (--auth-tokens): viewer and operator pages (issue 18).
  add_test(NAME hmi_login
    COMMAND ${NODE_EXE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/hmi/login.test.js)
  set_tests_properties(hmi_login PROPERTIES ENVIRONMENT "${HMI_TEST_ENV}" TIMEOUT 120
                       RESOURCE_LOCK hmi_browser)
  set_tests_properties(hmi_protocol hmi_page hmi_operator hmi_rebind hmi_e2e_browser PROPERTIES
    ENVIRONMENT "${HMI_TEST_ENV}" TIMEOUT 120)
  # A headless Chromium start takes 20-70 s on this shared 2-core VM (load 15-35): the browser
  # tests get more time before ctest kills them (a kill limit, not a figure any test asserts).
  set_tests_properties(hmi_page hmi_operator hmi_rebind hmi_e2e_browser PROPERTIES TIMEOUT 400)
  set_tests_properties(hmi_e2e_browser PROPERTIES SKIP_RETURN_CODE 77)
  # press-cell --live --hmi from the page: E-stop, ErrorStop and its alarm with the cell up, then
  # Reset, Power on, Start back to stroking (tests/hmi/live_cell.js).
  add_test(NAME hmi_live_cell COMMAND ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/hmi/live_cell.js)
  set_tests_properties(hmi_live_cell PROPERTIES ENVIRONMENT "${HMI_TEST_ENV}" TIMEOUT 180
    SKIP_RETURN_CODE 77 RESOURCE_LOCK hmi_browser)
  # The shift-long soak: label soak, left out of `make test`, run by `make soak` (SOAK_MINUTES=3
  # make soak for a short one).
  add_test(NAME hmi_soak COMMAND ${NODE_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/hmi/soak.js)
  set_tests_properties(hmi_soak PROPERTIES ENVIRONMENT "${HMI_TEST_ENV}" TIMEOUT 7200
    SKIP_RETURN_CODE 77 RESOURCE_LOCK hmi_browser LABELS soak)
  # Each browser test starts Chromium (heavy on 2 cores): never two at once.
  set_tests_properties(hmi_page hmi_operator hmi_rebind hmi_e2e_browser PROPERTIES RESOURCE_LOCK hmi_browser)
endif()
