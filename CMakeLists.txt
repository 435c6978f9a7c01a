cmake_minimum_required(VERSION 3.16)
project(servo_press C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(PRESS_WERROR "Treat warnings as errors (on under CI)" OFF)
option(PRESS_SANITIZE "Build everything with ASan+UBSan" OFF)

# POSIX interfaces (clock_nanosleep, mlockall, ...) with C11.
add_compile_definitions(_GNU_SOURCE)
add_compile_options(-Wall -Wextra -Wshadow -Wconversion -Wstrict-prototypes)
if(PRESS_WERROR)
  add_compile_options(-Werror)
endif()
if(PRESS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(CycloneDDS REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)

# Where the repository lives, so programs and tests find config/ and profiles/ by default.
set(PRESS_SOURCE_DIR ${CMAKE_SOURCE_DIR})

enable_testing()

add_subdirectory(model)    # pure press model: kinematics, dynamics, drive train, config, profiles, cam
add_subdirectory(idl)      # the DDS contract (press.idl) and the helpers that open it
add_subdirectory(plant)    # press-plant: simulated drive, motor, reducer, mechanism, workpiece
add_subdirectory(runtime)  # press-runtime: the 1 kHz master
add_subdirectory(hmi-bridge)
add_subdirectory(cli)      # pressctl and press-cell
add_subdirectory(tests)
