# pressctl (one program, a file per sub-command area) and press-cell (the cell launcher).
file(GLOB PRESSCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pressctl*.c)
add_executable(pressctl ${PRESSCTL_SOURCES})
target_include_directories(pressctl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pressctl PRIVATE pressmodel press_dds)
target_compile_definitions(pressctl PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
