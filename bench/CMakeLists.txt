# Google Benchmark programs, one folder per module: bench/<module>/CMakeLists.txt
foreach(module ${STOCKLINE_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
