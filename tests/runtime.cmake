# press-runtime: trajectory (model/traj), CiA 402 master, PLCopen axis, supervision, the cycle
# against the plant library, and the process in lockstep against the real press-plant.
press_unit_test(test_traj test_traj.c)

# The core against the plant library, in-process.
function(runtime_sim_test name)
  press_unit_test(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pressrt plantsim)
endfunction()
runtime_sim_test(test_runtime test_runtime.c)
