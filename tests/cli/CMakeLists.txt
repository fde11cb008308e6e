stockline_test(test_cli SOURCES test_cli.cpp LIBS stockline::core LABELS unit)
stockline_test(test_demo SOURCES test_demo.cpp LIBS stockline::core nlohmann_json::nlohmann_json LABELS physics
               TIMEOUT 1500)  # 612 s measured on the 2-core machine under a load of 6
stockline_test(test_cli_tools SOURCES test_cli_tools.cpp LIBS stockline::core LABELS unit)
