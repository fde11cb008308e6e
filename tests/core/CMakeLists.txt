stockline_test(test_core_config SOURCES test_config.cpp LIBS stockline::core LABELS unit)
stockline_test(test_core_store SOURCES test_store.cpp LIBS stockline::core LABELS unit)
stockline_test(test_core_contracts SOURCES test_angle_law_file.cpp test_chute.cpp test_helpers_contracts.cpp
               LIBS stockline::core LABELS unit)
