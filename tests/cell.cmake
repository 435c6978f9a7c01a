# The press cell: press-cell (launcher, supervision, summary, plots) and pressctl's client
# commands. The unit test checks the summary figures on synthetic recordings; the integration
# scripts start the real processes, each on a DDS domain of its own (test_cell_tool domain).
press_unit_test(test_cell_report test_cell_report.c ${PRESS_SOURCE_DIR}/cli/cell_report.c
                ${PRESS_SOURCE_DIR}/cli/cell_csv.c)
target_include_directories(test_cell_report PRIVATE ${PRESS_SOURCE_DIR}/cli)
target_link_libraries(test_cell_report PRIVATE pressclient)

add_executable(test_cell_tool test_cell_tool.c)
target_link_libraries(test_cell_tool PRIVATE press_dds PkgConfig::CJSON)
