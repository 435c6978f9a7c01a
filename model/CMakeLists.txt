# libpressmodel: the pure press model that every process and tool links (kinematics, dynamics,
# drive train, config, motion laws, profiles, cam tables, trajectories, feedforward, sizing).
# No DDS, no globals, no clocks; file access only in fileio.c.
file(GLOB PRESSMODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.c)
add_library(pressmodel STATIC ${PRESSMODEL_SOURCES})
target_include_directories(pressmodel PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(pressmodel PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
target_link_libraries(pressmodel PUBLIC PkgConfig::CJSON PkgConfig::INIH m)
