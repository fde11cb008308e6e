# Every tracked C++ file is clang-format clean (label unit, default suite).
add_test(NAME format.clang_format COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(format.clang_format PROPERTIES LABELS unit TIMEOUT 300)
