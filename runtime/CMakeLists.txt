# press-runtime: the 1 kHz master. `pressrt` is the pure core (CiA 402 master, PLCopen axis,
# supervision, the cycle, SPSC rings, histograms): no DDS, no threads, no clocks, so tests run it
# in-process against the plant library. The process (src/main.c and src/shell_*.c) wraps it with
# a realtime thread, DDS and the profile store.
add_library(pressrt STATIC
  src/spsc.c src/cia402.c src/plc.c src/sup.c src/hist.c src/rt.c src/diepro.c src/learn.c src/comp.c src/fbloop.c src/bdc.c)
target_include_directories(pressrt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pressrt PUBLIC pressmodel m)

add_executable(press-runtime src/main.c src/shell_rt.c src/shell_nrt.c src/shell_req.c
  src/shell_truth.c)
target_link_libraries(press-runtime PRIVATE pressrt press_dds pressmodel pthread)
target_compile_definitions(press-runtime PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
