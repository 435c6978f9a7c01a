# plantsim: the pure plant library (CiA 402 drive, motor, reducer, mechanism, workpiece); no DDS,
# no clocks, no globals. press-plant: the thin process that runs it on DDS (lockstep or realtime).
add_library(plantsim STATIC src/plant.c src/cia402.c src/sync.c)
target_include_directories(plantsim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(plantsim PUBLIC pressmodel m)

add_executable(press-plant src/main.c)
target_link_libraries(press-plant PRIVATE plantsim press_dds pressmodel)
target_compile_definitions(press-plant PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")

# Benchmark (not a test): one simulated 1 ms cycle in-process.
add_executable(bench_plant src/bench_plant.c)
target_link_libraries(bench_plant PRIVATE plantsim pressmodel)
target_compile_definitions(bench_plant PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
