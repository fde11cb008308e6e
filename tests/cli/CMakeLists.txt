stockline_test(test_cli SOURCES test_cli.cpp LIBS stockline::core LABELS unit)
