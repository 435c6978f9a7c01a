# pressctl (one program, a file per sub-command area) and press-cell (the cell launcher).
file(GLOB PRESSCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pressctl*.c)
add_executable(pressctl ${PRESSCTL_SOURCES})
target_include_directories(pressctl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pressctl PRIVATE pressmodel press_dds)
target_compile_definitions(pressctl PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")

# The client side of the DDS contract (commands, uploads, PressState CSV), one implementation shared
# by pressctl's client commands and press-cell.
file(GLOB PRESS_CLIENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/client_*.c)
add_library(pressclient STATIC ${PRESS_CLIENT_SOURCES})
target_include_directories(pressclient PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pressclient PUBLIC pressmodel press_dds)
target_link_libraries(pressctl PRIVATE pressclient)

# press-cell: the cell launcher (press_cell.c and its cell_*.c modules).
file(GLOB PRESS_CELL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/press_cell.c
     ${CMAKE_CURRENT_SOURCE_DIR}/cell_*.c)
add_executable(press-cell ${PRESS_CELL_SOURCES})
target_link_libraries(press-cell PRIVATE pressclient pressplot)
target_compile_definitions(press-cell PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")

# Plots through gnuplot (plot.h), shared by pressctl size and press-cell.
add_library(pressplot STATIC plot.c)
target_include_directories(pressplot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pressctl PRIVATE pressplot)
