# press-runtime: trajectory (model/traj), CiA 402 master, PLCopen axis, supervision, the cycle
# against the plant library, and the process in lockstep against the real press-plant.
press_unit_test(test_traj test_traj.c)
