# The DDS contract: press.idl compiled by idlc, plus press_dds (participant on the loopback
# config, one QoS per topic). idlc_generate gives an INTERFACE library whose generated .c would be
# compiled into every consumer; press_dds compiles it once and everything that talks DDS links
# press_dds (which also exports the generated header's folder).
idlc_generate(TARGET press_types FILES press.idl WARNINGS no-implicit-extensibility)
add_library(press_dds STATIC press_dds.c press_json.c)
target_link_libraries(press_dds PRIVATE press_types PUBLIC CycloneDDS::ddsc PkgConfig::CJSON m)
# pdds_axis_state_name spells the states from model/axis_state (the one table).
target_link_libraries(press_dds PUBLIC pressmodel)
target_include_directories(press_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_compile_definitions(press_dds PRIVATE PRESS_SOURCE_DIR="${PRESS_SOURCE_DIR}")
# The generated code is not ours to keep warning-free under -Wconversion.
target_compile_options(press_dds PRIVATE -Wno-conversion -Wno-sign-conversion)
# Our own code in the library keeps the project's warnings.
set_source_files_properties(press_dds.c press_json.c PROPERTIES COMPILE_OPTIONS "-Wconversion")
