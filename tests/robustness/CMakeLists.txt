# Robustness suite (docs/robustness.md): mutated configs of every shipped kind, malformed HDF5 and CSV inputs
# for every subcommand that reads files, bad output paths, a full disk, SIGKILL and resume. Label
# `robustness`; the fast part (a sample of the corpus, the outputs, the full disk and the simulate kill) runs
# in the default suite, the whole corpus and every kill under `robustness;slow`.
add_executable(make_bad_h5 make_bad_h5.cpp)
target_link_libraries(make_bad_h5 PRIVATE stockline::hdf5 stockline::warnings)
# Every object of a damaged file read through core::H5Reader in every way (the data part runs it on each).
add_executable(read_all_h5 read_all_h5.cpp)
target_link_libraries(read_all_h5 PRIVATE stockline::core stockline::hdf5 stockline::warnings)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND TARGET h5_same)
  set(_args ${CMAKE_CURRENT_SOURCE_DIR}/robustness.py --stockline $<TARGET_FILE:stockline>
            --bad-h5 $<TARGET_FILE:make_bad_h5> --read-all $<TARGET_FILE:read_all_h5> --h5-same $<TARGET_FILE:h5_same> --src ${PROJECT_SOURCE_DIR})
  add_test(NAME robustness.fast
           COMMAND ${Python3_EXECUTABLE} ${_args} --work ${CMAKE_CURRENT_BINARY_DIR}/fast --part configs --part data
                   --part outputs --part disk --part kill-simulate --limit 60)
  set_tests_properties(robustness.fast PROPERTIES LABELS robustness TIMEOUT 900)
  add_test(NAME robustness.corpus
           COMMAND ${Python3_EXECUTABLE} ${_args} --work ${CMAKE_CURRENT_BINARY_DIR}/corpus --part configs --part data
                   --part outputs --part disk --part kill --report ${CMAKE_CURRENT_BINARY_DIR}/corpus.json)
  set_tests_properties(robustness.corpus PROPERTIES LABELS "robustness;slow" TIMEOUT 7200)
endif()
# Under the asan preset (address + undefined sanitizers): every data-file case and a seeded sample of 1 500
# mutated configs, the bad outputs; a sanitizer report in any process counts as a failure (its text under
# asan-logs/). Only in the asan build tree, label `asan`, so never part of the default suite:
#   cmake --build --preset asan --target stockline make_bad_h5 read_all_h5 h5_same
#   ctest --preset asan-robustness
if(STOCKLINE_SANITIZE AND Python3_Interpreter_FOUND AND TARGET h5_same)
  add_test(NAME robustness.asan
           COMMAND ${Python3_EXECUTABLE} ${_args} --work ${CMAKE_CURRENT_BINARY_DIR}/asan --part configs --part data
                   --part outputs --limit-configs 1500 --limit-data 0 --no-plot --seed 2027
                   --sanitizer-logs ${CMAKE_CURRENT_BINARY_DIR}/asan-logs --report ${CMAKE_CURRENT_BINARY_DIR}/asan.json)
  set_tests_properties(robustness.asan PROPERTIES LABELS "asan;robustness;slow" TIMEOUT 10800)
endif()
