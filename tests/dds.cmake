# The DDS tool chain: idlc-generated types, loopback config, one sample each way.
press_unit_test(test_dds_smoke test_dds_smoke.c)
target_link_libraries(test_dds_smoke PRIVATE press_dds)
