# The Python package `priorlab` (docs/python.md): pure Python in python/priorlab/ plus the
# extension _priorlab (pybind11), laid out in the build tree as an install has it:
#   build/python/priorlab/                      (PYTHONPATH=build/python)
#   P/lib/python3/dist-packages/priorlab/       (PYTHONPATH=P/lib/python3/dist-packages)
# Both find the plugins relative to themselves (priorlab/__init__.py, plugin_folders).
# Debian's interpreter, which has the numpy and pandas tools/bootstrap installs (a pyenv shim
# earlier on PATH has neither).
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python3 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

set(PRIORLAB_PYTHON_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "")
set(PRIORLAB_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "")
pybind11_add_module(_priorlab MODULE NO_EXTRAS src/module.cpp)
target_link_libraries(_priorlab PRIVATE priorlab_core)
set_target_properties(_priorlab PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PRIORLAB_PYTHON_DIR}/priorlab
                                           CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

file(GLOB priorlab_python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/priorlab/*.py)
set(priorlab_python_copies)
foreach(src ${priorlab_python_sources})
  get_filename_component(name ${src} NAME)
  set(dst ${PRIORLAB_PYTHON_DIR}/priorlab/${name})
  add_custom_command(OUTPUT ${dst} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${dst} DEPENDS ${src}
                     COMMENT "" VERBATIM)
  list(APPEND priorlab_python_copies ${dst})
endforeach()
add_custom_target(priorlab_python ALL DEPENDS ${priorlab_python_copies} _priorlab)

set(PRIORLAB_INSTALL_PYTHON_DIR ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages/priorlab)
install(TARGETS _priorlab LIBRARY DESTINATION ${PRIORLAB_INSTALL_PYTHON_DIR})
install(FILES ${priorlab_python_sources} DESTINATION ${PRIORLAB_INSTALL_PYTHON_DIR})
