# Benchmarks (issue 9): build targets only, never registered with CTest. They print figures and
# never assert on speed; `make bench` runs the driver, press-bench (tests/bench/press_bench.sh),
# which writes build/bench/results.json and prints one table. Figures mean something only from a
# RelWithDebInfo or Release build (the top-level Makefile builds RelWithDebInfo).
#   bench_cycle  the runtime's core against plantsim in-process, no DDS: us per cycle p50/p99,
#                the in-process simulation speed; instructions per cycle under callgrind
#   bench_sub    one extra PressState subscriber process (the DDS-subscriber load of item 6)
#   press-bench  the driver (a wrapper that knows this build's bin/ and the source tree)
add_executable(bench_cycle ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_cycle.c)
target_link_libraries(bench_cycle PRIVATE pressrt plantsim pressmodel ${CMOCKA_LIB} m)
target_compile_definitions(bench_cycle PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")

add_executable(bench_sub ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_sub.c)
target_link_libraries(bench_sub PRIVATE press_dds pressmodel)

set(PRESS_BENCH_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/bench/press_bench.sh)
set(PRESS_BENCH_BIN_DIR ${CMAKE_BINARY_DIR}/bin)
set(PRESS_BENCH_OUT_DIR ${CMAKE_BINARY_DIR}/bench)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/bench/press-bench.in ${CMAKE_BINARY_DIR}/bin/press-bench
               @ONLY FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ
               GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)

add_executable(bench_upload ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_upload.c)
target_link_libraries(bench_upload PRIVATE pressclient)

# bench_answer: command and upload answer latency (issue 19), run with 0 and 10 bench_sub.
add_executable(bench_answer ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_answer.c)
target_link_libraries(bench_answer PRIVATE pressclient)
