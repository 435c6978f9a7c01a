# press-runtime: trajectory (model/traj), CiA 402 master, PLCopen axis, supervision, the cycle
# against the plant library, and the process in lockstep against the real press-plant.
press_unit_test(test_traj test_traj.c)

# The core against the plant library, in-process.
function(runtime_sim_test name)
  press_unit_test(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pressrt plantsim)
endfunction()
runtime_sim_test(test_runtime test_runtime.c)
runtime_sim_test(test_plc test_plc.c)
runtime_sim_test(test_cia402_master test_cia402_master.c)
runtime_sim_test(test_supervision test_supervision.c)
# Comparisons against the sampled cycle with the drive 1-10 cycles ahead or behind.
runtime_sim_test(test_runtime_ahead test_runtime_ahead.c)
# Loss of the link answered with Quick stop (CiA 402 0x6007 / 0x605A).
runtime_sim_test(test_runtime_link test_runtime_link.c)
runtime_sim_test(test_diepro test_diepro.c)
runtime_sim_test(test_learn test_learn.c)
runtime_sim_test(test_tonnage test_tonnage.c)
runtime_sim_test(test_comp test_comp.c)
# The full closed loop on the ram scale and the BDC offset (issue 16, items 1 and 4).
runtime_sim_test(test_fbloop test_fbloop.c)
# No allocation in the cycle: the allocator wrapped at link time, counting while the core runs.
runtime_sim_test(test_runtime_noalloc test_runtime_noalloc.c)
target_link_options(test_runtime_noalloc PRIVATE -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free)

# press-runtime against the real press-plant in lockstep (processes from ${CMAKE_BINARY_DIR}/bin,
# a domain from pdds_domain_reserve): tracking, swap at TDC, rejected upload, restart reload.
add_executable(test_runtime_lockstep test_runtime_lockstep.c)
target_link_libraries(test_runtime_lockstep PRIVATE pressclient pressmodel ${CMOCKA_LIB} m)
target_compile_definitions(test_runtime_lockstep PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
add_test(NAME test_runtime_lockstep COMMAND test_runtime_lockstep ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(test_runtime_lockstep PROPERTIES TIMEOUT 90
  ENVIRONMENT "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR};PRESS_DDS_CONFIG=${PRESS_SOURCE_DIR}/config/cyclonedds-local.xml")
