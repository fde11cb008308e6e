file(GLOB STOCKLINE_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(stockline main.cpp common.cpp kinds.cpp subprocess.cpp study_accuracy.cpp ${STOCKLINE_CMD_SOURCES})
target_link_libraries(stockline PRIVATE stockline::core CLI11::CLI11 OpenMP::OpenMP_CXX stockline::warnings
  $<$<TARGET_EXISTS:stockline_dem>:stockline::dem>
  $<$<TARGET_EXISTS:stockline_calibrate>:stockline::calibrate>
  $<$<TARGET_EXISTS:stockline_fit>:stockline::fit>
  $<$<TARGET_EXISTS:stockline_growth>:stockline::growth>
  $<$<TARGET_EXISTS:stockline_design>:stockline::design>)
target_compile_definitions(stockline PRIVATE STOCKLINE_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
# STOCKLINE_HAVE_DEM etc.: a subcommand file compiles its real body only when its module is built.
foreach(m dem calibrate fit growth design)
  string(TOUPPER ${m} M)
  if(TARGET stockline_${m})
    target_compile_definitions(stockline PRIVATE STOCKLINE_HAVE_${M}=1)
  endif()
endforeach()
# `study sweep` spreads cases over MPI ranks when OpenMPI is found (apps/cmd_study.cpp).
if(MPI_CXX_FOUND)
  target_link_libraries(stockline PRIVATE MPI::MPI_CXX)
  target_compile_definitions(stockline PRIVATE STOCKLINE_HAVE_MPI=1)
endif()
# The binary sits at the top of the build folder: build/release/stockline
set_target_properties(stockline PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The demo's embedded default configs.
file(GLOB STOCKLINE_DEMO_CONFIGS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/demo/*.toml)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/demo_configs.hpp
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/demo_configs.hpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_configs.cmake
  DEPENDS ${STOCKLINE_DEMO_CONFIGS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_configs.cmake
  COMMENT "Embedding configs/demo/*.toml")
target_sources(stockline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/demo_configs.hpp)
target_include_directories(stockline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
