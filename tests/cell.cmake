# The press cell: press-cell (launcher, supervision, summary, plots) and pressctl's client
# commands. The unit test checks the summary figures on synthetic recordings; the integration
# scripts start the real processes, each on a DDS domain of its own (test_cell_tool domain).
press_unit_test(test_cell_report test_cell_report.c ${PRESS_SOURCE_DIR}/cli/cell_report.c
                ${PRESS_SOURCE_DIR}/cli/cell_csv.c)
target_include_directories(test_cell_report PRIVATE ${PRESS_SOURCE_DIR}/cli)
target_link_libraries(test_cell_report PRIVATE pressclient)

press_unit_test(test_cell_proc test_cell_proc.c ${PRESS_SOURCE_DIR}/cli/cell_proc.c)
target_include_directories(test_cell_proc PRIVATE ${PRESS_SOURCE_DIR}/cli)

add_executable(test_cell_tool test_cell_tool.c)
target_link_libraries(test_cell_tool PRIVATE press_dds PkgConfig::CJSON)

# The integration scripts need both processes; until press-runtime is part of the build they are
# not registered (a missing executable would fail them for a reason that is not the cell's).
if(TARGET press-runtime AND TARGET press-plant)
foreach(t test_cell_lockstep test_cell_child_killed test_cell_exit_codes test_pressctl_upload
          test_pressctl_refused test_pressctl_record test_cell_cpu
          test_pressctl_reset_stats test_cell_live test_pressctl_select_full
          test_pressctl_alarm_message test_pressctl_plant_dies_at_rest
          test_pressctl_learn test_cell_tonnage)
  add_test(NAME ${t}
           COMMAND ${CMAKE_BINARY_DIR}/bin/test_cell_tool domain bash
                   ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh ${CMAKE_BINARY_DIR}/bin ${PRESS_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/${t})
  # Each runs well under a minute; the timeout only catches a hang.
  set_tests_properties(${t} PROPERTIES TIMEOUT 120 ENVIRONMENT "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR}")
endforeach()
# Needs a user and mount namespace (unshare -rm) for its tmpfs; skipped where not permitted.
set_tests_properties(test_pressctl_select_full PROPERTIES SKIP_RETURN_CODE 77)
endif()

# Die protection (issue 16): a double blank stops stroke 7; 100 strokes with scatter do not trip
# (about a minute alone in lockstep: a longer timeout).
if(TARGET press-runtime AND TARGET press-plant)
foreach(v double_blank scatter)
  set(arg "")
  if(v STREQUAL scatter)
    set(arg --scatter)
  endif()
  add_test(NAME test_cell_die_protection_${v}
           COMMAND ${CMAKE_BINARY_DIR}/bin/test_cell_tool domain bash
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_cell_die_protection.sh ${CMAKE_BINARY_DIR}/bin
                   ${PRESS_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/test_cell_die_protection_${v}
                   ${arg})
  set_tests_properties(test_cell_die_protection_${v} PROPERTIES TIMEOUT 400
                       ENVIRONMENT "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR}")
endforeach()
endif()

# Holding the ram (issue 16's acceptance): 10 soft-motion strokes on the realistic plant, and the
# hard case (1.3 x force, 10 % scatter, 10 % mismatch); about 10 s each alone in lockstep.
if(TARGET press-runtime AND TARGET press-plant)
foreach(v soft hard)
  set(arg "")
  if(v STREQUAL hard)
    set(arg --hard)
  endif()
  add_test(NAME test_cell_hold_${v}
           COMMAND ${CMAKE_BINARY_DIR}/bin/test_cell_tool domain bash
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_cell_hold.sh ${CMAKE_BINARY_DIR}/bin
                   ${PRESS_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/test_cell_hold_${v} ${arg})
  set_tests_properties(test_cell_hold_${v} PROPERTIES TIMEOUT 180
                       ENVIRONMENT "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR}")
endforeach()
endif()
