stockline_test(test_design
  SOURCES test_design.cpp
  LIBS stockline::design
  LABELS unit)
stockline_test(test_design_cli
  SOURCES test_design_cli.cpp
  LIBS stockline::design
  LABELS unit)
