press_unit_test(test_kin test_kin.c)
press_unit_test(test_dyn test_dyn.c)
press_unit_test(test_drv test_drv.c)
press_unit_test(test_cfg test_cfg.c)
