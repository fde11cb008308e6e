stockline_test(test_core_config SOURCES test_config.cpp LIBS stockline::core LABELS unit)
stockline_test(test_core_store SOURCES test_store.cpp LIBS stockline::core LABELS unit)
