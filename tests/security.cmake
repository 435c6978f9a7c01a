# Deployment beyond loopback (issue 18): DDS Security roles on loopback, and hosts as network
# namespaces (tests/test_netns_*.sh, need root; they skip, exit 77, where namespaces cannot be
# made).
if(TARGET press-runtime AND TARGET press-plant)
foreach(t test_security_roles test_runtime_duplicate test_cell_presses test_bridge_login)
  add_test(NAME ${t}
           COMMAND ${CMAKE_BINARY_DIR}/bin/test_cell_tool domain bash
                   ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh ${CMAKE_BINARY_DIR}/bin ${PRESS_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/${t})
  set_tests_properties(${t} PROPERTIES TIMEOUT 120 ENVIRONMENT "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR}")
endforeach()
endif()

# Four hosts as network namespaces, with multicast discovery and with explicit peers.
if(TARGET press-runtime AND TARGET press-plant AND TARGET press-hmi-bridge)
foreach(mode multicast peers)
  set(t test_netns_${mode})
  add_test(NAME ${t}
           COMMAND ${CMAKE_BINARY_DIR}/bin/test_cell_tool domain bash
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_netns_cell.sh ${CMAKE_BINARY_DIR}/bin
                   ${PRESS_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/${t} ${mode})
  set_tests_properties(${t} PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77
                       LABELS netns ENVIRONMENT "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR}")
endforeach()
endif()
