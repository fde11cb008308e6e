file(GLOB STOCKLINE_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
# Subcommands that need a module, with the config kinds they run: COMMAND MODULE "KIND,...". When the
# module is switched off, cmd_COMMAND.cpp is left out and a stand-in generated from missing_command.cpp.in
# registers the subcommand and its kinds, which say plainly which module is missing. So no subcommand file
# needs a preprocessor switch for its own module.
set(STOCKLINE_MODULE_COMMANDS
  simulate dem "repose,trajectory,charging,sweep"
  bench dem ""
  calibrate calibrate "calibration,phi0-calibration"
  refit fit ""
  growth growth "growth"
  validate growth ""
  design design "design")
list(LENGTH STOCKLINE_MODULE_COMMANDS _n)
math(EXPR _last "${_n} - 1")
foreach(i RANGE 0 ${_last} 3)
  math(EXPR j "${i} + 1")
  math(EXPR k "${i} + 2")
  list(GET STOCKLINE_MODULE_COMMANDS ${i} CMD)
  list(GET STOCKLINE_MODULE_COMMANDS ${j} MODULE)
  list(GET STOCKLINE_MODULE_COMMANDS ${k} _kinds)
  string(REPLACE "," ";" _kinds "${_kinds}")
  if(NOT TARGET stockline_${MODULE})
    list(REMOVE_ITEM STOCKLINE_CMD_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cmd_${CMD}.cpp)
    set(REGISTER register_${CMD})
    set(KINDS "")
    foreach(kind IN LISTS _kinds)
      string(APPEND KINDS "\"${kind}\", ")
    endforeach()
    configure_file(missing_command.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/missing_${CMD}.cpp @ONLY)
    list(APPEND STOCKLINE_CMD_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/generated/missing_${CMD}.cpp)
  endif()
endforeach()
add_executable(stockline main.cpp common.cpp kinds.cpp subprocess.cpp study_accuracy.cpp ${STOCKLINE_CMD_SOURCES})
target_link_libraries(stockline PRIVATE stockline::core CLI11::CLI11 OpenMP::OpenMP_CXX stockline::warnings
  $<$<TARGET_EXISTS:stockline_dem>:stockline::dem>
  $<$<TARGET_EXISTS:stockline_calibrate>:stockline::calibrate>
  $<$<TARGET_EXISTS:stockline_fit>:stockline::fit>
  $<$<TARGET_EXISTS:stockline_growth>:stockline::growth>
  $<$<TARGET_EXISTS:stockline_design>:stockline::design>)
target_compile_definitions(stockline PRIVATE STOCKLINE_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
# The generated stand-ins (build tree) include common.hpp and kinds.hpp from here.
target_include_directories(stockline PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# STOCKLINE_HAVE_DEM etc.: for the files that use a module only in part (study sweep, the accuracy study).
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
