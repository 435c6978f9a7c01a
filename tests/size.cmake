# pressctl size: the sizing library (unit tests) and the command (CLI tests, bad input included).
press_unit_test(test_size test_size.c)

press_unit_test(test_size_cli test_size_cli.c)
target_link_libraries(test_size_cli PRIVATE PkgConfig::CJSON)
set_tests_properties(test_size_cli PROPERTIES ENVIRONMENT
  "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR};PRESSCTL=$<TARGET_FILE:pressctl>")

# Bad input and failed checks, one command each:
#   size_expect.sh CODE STREAM REGEX [--make OUT IN SEDEXPR]... COMMAND...
# (exit code 2 also requires an empty stdout: the error and no partial report). Broken inputs are
# made from the good ones by one sed edit, so that each test breaks exactly one thing.
set(SIZE_CMD $<TARGET_FILE:pressctl> size)
set(SIZE_TMP ${CMAKE_CURRENT_BINARY_DIR}/size-tmp)
set(SIZE_INI ${PRESS_SOURCE_DIR}/config/press-50t.ini)
set(SIZE_CAT ${PRESS_SOURCE_DIR}/config/catalogue.ini)
set(SIZE_SOFT ${PRESS_SOURCE_DIR}/profiles/soft-motion.json)
file(MAKE_DIRECTORY ${SIZE_TMP})
function(size_cli_test name code stream regex)
  add_test(NAME size_cli_${name}
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/size_expect.sh ${code} ${stream} ${regex} ${ARGN})
  set_tests_properties(size_cli_${name} PROPERTIES ENVIRONMENT "PRESS_SOURCE_DIR=${PRESS_SOURCE_DIR}")
endfunction()
# A profile made from soft-motion.json by one sed edit.
function(size_cli_profile_test name code stream regex edit)
  size_cli_test(${name} ${code} ${stream} ${regex} --make ${SIZE_TMP}/${name}.json ${SIZE_SOFT}
    ${edit} ${SIZE_CMD} --profile ${SIZE_TMP}/${name}.json)
endfunction()

size_cli_test(help 0 stdout "usage: pressctl size" ${SIZE_CMD} --help)
size_cli_test(unknown_option 2 stderr "unknown option '--bogus'" ${SIZE_CMD} --bogus)
size_cli_test(positional_argument 2 stderr "unexpected argument 'extra'" ${SIZE_CMD} extra)
size_cli_test(option_without_value 2 stderr "--config needs a value" ${SIZE_CMD} --config)

size_cli_test(config_missing 2 stderr "/nonexistent/press.ini: cannot open"
  ${SIZE_CMD} --config /nonexistent/press.ini)
size_cli_test(config_invalid 2 stderr "bad.ini: \\[mechanism\\] m3_kg = -5: must be > 0"
  --make ${SIZE_TMP}/bad.ini ${SIZE_INI} "s/^m3_kg = .*/m3_kg = -5/"
  ${SIZE_CMD} --config ${SIZE_TMP}/bad.ini)

size_cli_test(profile_missing 2 stderr "/nonexistent/p.json: cannot open"
  ${SIZE_CMD} --profile /nonexistent/p.json)
size_cli_profile_test(profile_truncated 2 stderr "truncated.json: .*not valid JSON" "5,$d")
size_cli_profile_test(profile_unknown_field 2 stderr "unknown field 'bogus'"
  [=[s/"forces_N": \[\(.*\)\]/"forces_N": [\1], "bogus": 1/]=])
# Profiles the motor cannot do: too fast for 3700 rpm, over the peak torque, over the RMS torque.
size_cli_profile_test(profile_too_fast_for_the_motor 2 stderr "crank speed .* exceeds 7.44 rad/s"
  [=[s/"t_s": 0.5, "height_m": 0.040/"t_s": 0.3, "height_m": 0.040/]=])
size_cli_profile_test(profile_over_peak_torque 2 stderr "motor torque .* exceeds the peak torque 400 Nm"
  [=[s/"forces_N": \[.*\]/"forces_N": [0, 187000, 319600, 416500, 450500, 187000, 0]/]=])
size_cli_profile_test(profile_over_rms_torque 2 stderr "RMS motor torque .* exceeds the permissible 126 Nm"
  [=[s/"forces_N": \[.*\]/"forces_N": [0, 143000, 244400, 318500, 344500, 143000, 0]/]=])

size_cli_test(csv_unwritable 2 stderr "/nonexistent/x.csv: cannot write" ${SIZE_CMD} --csv /nonexistent/x.csv)
size_cli_test(plots_not_a_folder 2 stderr "press-50t.ini: not a folder" ${SIZE_CMD} --plots ${SIZE_INI})
size_cli_test(plots_without_gnuplot 2 stderr "cannot start /nonexistent/gnuplot"
  env PRESS_GNUPLOT=/nonexistent/gnuplot ${SIZE_CMD} --plots ${SIZE_TMP}/plots-no-gnuplot)

size_cli_test(catalogue_missing 2 stderr "/nonexistent/cat.ini: cannot open"
  env PRESS_CATALOGUE=/nonexistent/cat.ini ${SIZE_CMD} --select)
size_cli_test(catalogue_invalid 2 stderr "bad-cat.ini: \\[reducer.sew-10.41\\] efficiency = 1.5: must be in \\(0, 1\\]"
  --make ${SIZE_TMP}/bad-cat.ini ${SIZE_CAT} "0,/^efficiency = 0.96 .*/s//efficiency = 1.5/"
  env PRESS_CATALOGUE=${SIZE_TMP}/bad-cat.ini ${SIZE_CMD} --select)

# Checks that fail are exit 1 with the full report: an inertia ratio above 3 with a small rotor.
# Eq. 10 when the forming runs faster (contact at 1.6 rad/s: motoring peak power above 18.6 kW)
# is one of the drive checks `pressctl profile check` and the runtime apply too (drvcheck.h):
# like the peak and RMS torque above, the profile is refused (exit 2) with the validator's words.
size_cli_test(inertia_ratio_check_fails 1 stdout "\\[FAIL\\] Eq. 14 inertia ratio"
  --make ${SIZE_TMP}/small-rotor.ini ${SIZE_INI} "s/^rotor_inertia_kgm2 = .*/rotor_inertia_kgm2 = 0.002/"
  ${SIZE_CMD} --config ${SIZE_TMP}/small-rotor.ini)
size_cli_profile_test(power_check_fails 2 stderr "motoring peak power .* is not below the motor's rated 18.60 kW"
  [=[s/"law": "modified_sine", "crank_speed_rad_s": 0.76/"law": "modified_sine", "crank_speed_rad_s": 1.6/]=])
# --select with no feasible combination (the catalogue without the Parker) is exit 1.
size_cli_test(select_none_feasible 1 stdout "4 motors x 4 reducers, 0 feasible"
  --make ${SIZE_TMP}/no-parker.ini ${SIZE_CAT} "/^\\[motor.parker-m2053090\\]/,/^$/d"
  env PRESS_CATALOGUE=${SIZE_TMP}/no-parker.ini ${SIZE_CMD} --select)
