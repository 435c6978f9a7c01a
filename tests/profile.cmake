# Motion profiles and cam tables (issue 3): laws, parser, compiler, validation, the profile library.
press_unit_test(test_law test_law.c)
press_unit_test(test_profile test_profile.c)

# The parser and validator under AddressSanitizer and UndefinedBehaviorSanitizer: random bytes,
# truncations and mutations of the library's files. The model sources are compiled into this
# target with the sanitizer flags (the pressmodel library itself is not instrumented).
set(PROF_SAN_MODEL kin dyn drv cfg diag fileio cam ff law profile_parse profile_compile
    profile_validate drvcheck)
set(PROF_SAN_SOURCES test_profile_fuzz.c)
foreach(m ${PROF_SAN_MODEL})
  list(APPEND PROF_SAN_SOURCES ${PRESS_SOURCE_DIR}/model/src/${m}.c)
endforeach()
add_executable(test_profile_fuzz ${PROF_SAN_SOURCES})
target_include_directories(test_profile_fuzz PRIVATE ${PRESS_SOURCE_DIR}/model/include)
target_compile_definitions(test_profile_fuzz PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
target_compile_options(test_profile_fuzz PRIVATE -fsanitize=address,undefined
                       -fno-sanitize-recover=all -fno-omit-frame-pointer)
target_link_options(test_profile_fuzz PRIVATE -fsanitize=address,undefined)
target_link_libraries(test_profile_fuzz PRIVATE PkgConfig::CJSON PkgConfig::INIH ${CMOCKA_LIB} m)
add_test(NAME test_profile_fuzz COMMAND test_profile_fuzz)
set_tests_properties(test_profile_fuzz PROPERTIES ENVIRONMENT
                     "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR};ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")

# Benchmark (not a test, not registered with CTest): compile a 10,000-point profile, evaluate the
# cam. Build it with -DCMAKE_BUILD_TYPE=Release for figures that mean something.
add_executable(bench_profile bench_profile.c)
target_link_libraries(bench_profile PRIVATE pressmodel m)

# pressctl profile check: verdicts, messages and exit codes (0 valid, 1 invalid, 2 usage / I/O).
add_test(NAME test_profile_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_profile_cli.sh
                                       ${CMAKE_BINARY_DIR}/bin ${PRESS_SOURCE_DIR})
set_tests_properties(test_profile_cli PROPERTIES TIMEOUT 60)
