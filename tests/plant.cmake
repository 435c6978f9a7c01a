# plant: plantsim in-process (cascade, integrator, tracking, faults, workpiece, encoders), the
# CiA 402 state machine table-driven, and a lockstep exchange over DDS with the real press-plant.
press_unit_test(test_plant test_plant.c)
target_link_libraries(test_plant PRIVATE plantsim)
press_unit_test(test_cia402_drive test_cia402_drive.c)
target_link_libraries(test_cia402_drive PRIVATE plantsim)
