# python/: the `stockline` Python package (pybind11 extension stockline._core + python/stockline/*.py),
# importable from the build tree (PYTHONPATH=build/release/python) and installed by `cmake --install`
# (docs/python.md). Needs the growth and fit modules; core, fit and growth are compiled position-independent
# for it (the DEM engine is not part of the module).
set(_py_pkg ${CMAKE_CURRENT_BINARY_DIR}/stockline)
pybind11_add_module(stockline_python MODULE src/bindings.cpp)
set_target_properties(stockline_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${_py_pkg})
target_link_libraries(stockline_python PRIVATE stockline::growth stockline::fit stockline::core)
set_target_properties(stockline_core stockline_fit stockline_growth PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The pure-Python part is copied next to the extension, so the build tree holds the whole package.
file(GLOB _py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/stockline/*.py)
foreach(f ${_py_sources})
  get_filename_component(_n ${f} NAME)
  add_custom_command(TARGET stockline_python POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${_py_pkg}/${_n} VERBATIM)
endforeach()
# Installed into the interpreter's site-packages under the install prefix (Debian: dist-packages).
execute_process(
  COMMAND ${Python_EXECUTABLE} -c
          "import sys; d = 'dist' if any(p.endswith('dist-packages') for p in sys.path) else 'site'; print('lib/python%d.%d/%s-packages' % (sys.version_info[0], sys.version_info[1], d))"
  OUTPUT_VARIABLE _py_rel OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT _py_rel)
  set(_py_rel "lib/python3/dist-packages")
endif()
set(STOCKLINE_PYTHON_INSTALL_DIR "${_py_rel}" CACHE STRING
    "where cmake --install puts the stockline Python package, relative to the install prefix")
install(TARGETS stockline_python LIBRARY DESTINATION ${STOCKLINE_PYTHON_INSTALL_DIR}/stockline)
install(FILES ${_py_sources} DESTINATION ${STOCKLINE_PYTHON_INSTALL_DIR}/stockline)
if(STOCKLINE_BUILD_TESTS)
  find_program(STOCKLINE_PYTEST NAMES pytest-3 pytest)
  if(STOCKLINE_PYTEST)
    add_test(NAME python.pytest
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python.pytest PROPERTIES LABELS "unit;python" TIMEOUT 600
      ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};STOCKLINE_BINARY=$<TARGET_FILE:stockline>;STOCKLINE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    # cmake --install into a scratch prefix, then import the installed package from there.
    set(_inst ${CMAKE_CURRENT_BINARY_DIR}/install-test)
    add_test(NAME python.install
             COMMAND sh -c "rm -rf '${_inst}' && '${CMAKE_COMMAND}' --install '${PROJECT_BINARY_DIR}' --prefix '${_inst}' >/dev/null && cd / && PYTHONPATH='${_inst}/${STOCKLINE_PYTHON_INSTALL_DIR}' '${Python_EXECUTABLE}' -c \"import stockline, sys; assert stockline.__file__.startswith('${_inst}'), stockline.__file__; r = stockline.fit_flank([0.1, 0.2, 0.3, 0.4], [3.0, 5.8, 8.4, 10.8]); assert abs(r['b'] - 32) < 2, r; print('installed', stockline.__file__)\"")
    set_tests_properties(python.install PROPERTIES LABELS "unit;python" TIMEOUT 120)
  else()
    message(STATUS "python: pytest not found (Debian python3-pytest); the Python tests are not registered")
  endif()
endif()
