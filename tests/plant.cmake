# plant: plantsim in-process (cascade, integrator, tracking, faults, workpiece, encoders), the
# CiA 402 state machine table-driven, and a lockstep exchange over DDS with the real press-plant.
press_unit_test(test_plant test_plant.c)
target_link_libraries(test_plant PRIVATE plantsim)
press_unit_test(test_cia402_drive test_cia402_drive.c)
target_link_libraries(test_cia402_drive PRIVATE plantsim)

# Integration: a minimal master against the real press-plant process (lockstep) over DDS on a
# reserved domain and the loopback config.
press_unit_test(test_plant_lockstep test_plant_lockstep.c)
target_link_libraries(test_plant_lockstep PRIVATE press_dds)
target_compile_definitions(test_plant_lockstep PRIVATE PLANT_BIN="$<TARGET_FILE:press-plant>")
add_dependencies(test_plant_lockstep press-plant)
set_tests_properties(test_plant_lockstep PROPERTIES TIMEOUT 60)
