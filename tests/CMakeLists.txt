# Every test is registered with CTest. Unit tests are cmocka programs that link the libraries
# directly; integration tests start the real processes. Each area keeps its list in its own
# tests/<area>.cmake so that areas can grow independently.
find_library(CMOCKA_LIB cmocka REQUIRED)

# press_unit_test(NAME src...): a cmocka program registered as a CTest test.
function(press_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pressmodel ${CMOCKA_LIB} m)
  target_compile_definitions(${name} PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR}")
endfunction()

# A fresh DDS domain id per test run, so overlapping runs (and parallel tests) never meet.
# Integration tests take a base from the CTest environment and add their own offset.
file(GLOB PRESS_TEST_AREAS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(area ${PRESS_TEST_AREAS})
  include(${area})
endforeach()
