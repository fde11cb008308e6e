stockline_test(test_growth_unit
  SOURCES test_angle_laws.cpp test_volume_error.cpp test_config.cpp test_validation.cpp
  LIBS stockline::growth
  LABELS unit)
stockline_test(test_growth_physics
  SOURCES test_trajectory.cpp test_growth.cpp
  LIBS stockline::growth
  LABELS physics)
stockline_test(test_growth_published
  SOURCES test_published.cpp
  LIBS stockline::growth
  LABELS published)
stockline_test(test_growth_cli
  SOURCES test_cli_growth.cpp
  LIBS stockline::growth
  LABELS unit)
