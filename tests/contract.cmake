# The published contract (idl/README.md).
#   test_fastdds_client   a Fast DDS 2.9 client generated from idl/press.idl by fastddsgen and
#                         configured by config/fastdds-loopback.xml reads PressState and
#                         ContractInfo, sends commands (one of an unknown kind) and uploads against
#                         the real press-plant and press-runtime; fastdds-lan.xml must load
#   test_contract_lifecycle  5000 rejected uploads under distinct names: the runtime's RSS grows
#                         less than 2 MB, a late joiner sees a bounded number of ProfileStatus
#                         instances, pressctl lists 64 stored profiles completely, delete works
#   test_command_answers  every command answered: 300 from one client and 100 from fresh pressctl
#                         processes, at rest and while stroking (lockstep)
# Fast DDS and fastddsgen come from Debian (libfastrtps-dev, fastddsgen: .ci/install-deps).
find_program(FASTDDSGEN_EXE fastddsgen)
find_package(fastrtps QUIET)
find_package(fastcdr QUIET)
if(FASTDDSGEN_EXE AND fastrtps_FOUND AND fastcdr_FOUND AND TARGET press-runtime)
  enable_language(CXX)
  set(FASTDDS_GEN ${CMAKE_CURRENT_BINARY_DIR}/fastdds-gen)
  set(FASTDDS_GEN_SRC ${FASTDDS_GEN}/press.cxx ${FASTDDS_GEN}/pressPubSubTypes.cxx)
  add_custom_command(OUTPUT ${FASTDDS_GEN_SRC} ${FASTDDS_GEN}/press.h ${FASTDDS_GEN}/pressPubSubTypes.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${FASTDDS_GEN}
    COMMAND ${FASTDDSGEN_EXE} -replace -d ${FASTDDS_GEN} ${PRESS_SOURCE_DIR}/idl/press.idl
    DEPENDS ${PRESS_SOURCE_DIR}/idl/press.idl
    COMMENT "fastddsgen idl/press.idl")
  # The client's own source includes the generated headers: a target that generates them first,
  # or a parallel build of a fresh tree compiles press_fastdds_client.cpp before they exist.
  add_custom_target(press_fastdds_gen DEPENDS ${FASTDDS_GEN_SRC} ${FASTDDS_GEN}/press.h
                                              ${FASTDDS_GEN}/pressPubSubTypes.h)
  add_executable(press_fastdds_client fastdds/press_fastdds_client.cpp ${FASTDDS_GEN_SRC})
  add_dependencies(press_fastdds_client press_fastdds_gen)
  set_target_properties(press_fastdds_client PROPERTIES CXX_STANDARD 14)
  target_include_directories(press_fastdds_client PRIVATE ${FASTDDS_GEN})
  target_link_libraries(press_fastdds_client PRIVATE fastrtps fastcdr)
  # The generated code and Fast DDS's headers are not ours to keep warning-free.
  target_compile_options(press_fastdds_client PRIVATE -w)
  add_test(NAME test_fastdds_client
           COMMAND ${CMAKE_BINARY_DIR}/bin/test_cell_tool domain bash
                   ${CMAKE_CURRENT_SOURCE_DIR}/fastdds/test_fastdds_client.sh ${CMAKE_BINARY_DIR}/bin
                   ${PRESS_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/test_fastdds_client)
  set_tests_properties(test_fastdds_client PROPERTIES TIMEOUT 180)
else()
  message(WARNING "fastddsgen or Fast DDS (libfastrtps-dev) missing: test_fastdds_client is not "
                  "built (run .ci/install-deps)")
endif()

if(TARGET press-runtime)
  add_executable(test_contract_lifecycle test_contract_lifecycle.c)
  target_link_libraries(test_contract_lifecycle PRIVATE pressclient pressmodel m)
  add_test(NAME test_contract_lifecycle
           COMMAND ${CMAKE_BINARY_DIR}/bin/test_cell_tool domain
                   ${CMAKE_BINARY_DIR}/bin/test_contract_lifecycle ${CMAKE_BINARY_DIR}/bin
                   ${PRESS_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/test_contract_lifecycle)
  set_tests_properties(test_contract_lifecycle PROPERTIES TIMEOUT 400)
endif()

if(TARGET press-runtime AND TARGET press-plant)
  add_executable(test_answer_tool test_answer_tool.c)
  target_link_libraries(test_answer_tool PRIVATE pressclient pressmodel)
  add_test(NAME test_command_answers
           COMMAND ${CMAKE_BINARY_DIR}/bin/test_cell_tool domain bash
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_command_answers.sh ${CMAKE_BINARY_DIR}/bin
                   ${PRESS_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/test_command_answers)
  # About 2 minutes on a loaded machine; the timeout only catches a hang.
  set_tests_properties(test_command_answers PROPERTIES TIMEOUT 400)
endif()
