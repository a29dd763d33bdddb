# Python tests (label "python"): scripts run by the Python that sees vtkmodules
# (Debian's /usr/bin/python3, RBF_PYTHON_EXECUTABLE) with the build tree's rbfvolume package
# on PYTHONPATH, and, when ParaView is there, the same import test under pvpython.
# Rendering tests need a display: run ctest under xvfb-run (see Docs/Python.md).
if(NOT TARGET RBFVolume::PythonModules OR NOT RBF_PYTHON_EXECUTABLE)
  return()
endif()

# The classes the build wraps (one class per vtk*.h/.cxx pair, as the modules glob them).
set(RBF_WRAPPED_CLASSES)
foreach(_m Filters Rendering)
  file(GLOB _hs RELATIVE "${PROJECT_SOURCE_DIR}/${_m}" CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/${_m}/vtk*.h")
  foreach(_h IN LISTS _hs)
    get_filename_component(_c "${_h}" NAME_WE)
    if(EXISTS "${PROJECT_SOURCE_DIR}/${_m}/${_c}.cxx" AND TARGET "RBFVolume::${_m}")
      list(APPEND RBF_WRAPPED_CLASSES "${_c}")
    endif()
  endforeach()
endforeach()
set(RBF_WRAPPED_CLASSES "${RBF_WRAPPED_CLASSES}" CACHE INTERNAL "")

set(RBF_PY_TEST_OUT "${CMAKE_CURRENT_BINARY_DIR}/out")
file(MAKE_DIRECTORY "${RBF_PY_TEST_OUT}")
set(RBF_PY_TEST_ENV
  "PYTHONPATH=${RBF_PYTHON_BUILD_SITE}:${CMAKE_CURRENT_SOURCE_DIR}"
  "RBF_TEST_DATA_DIR=${RBF_TEST_DATA_DIR}"
  "RBF_TEST_OUTPUT_DIR=${RBF_PY_TEST_OUT}"
  "RBF_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "RBF_BINARY_DIR=${CMAKE_BINARY_DIR}")
# The examples and TestExpatFix run as a user would, without the preload: the rbfvolume
# package and the ParaView plugin apply the expat workaround themselves.
set(RBF_PY_TEST_ENV_NO_PRELOAD "${RBF_PY_TEST_ENV}")
if(RBF_EXPAT_FIX)
  # .vti files in Data/ cannot be read by VTK < 9.3 with Debian 12's expat without it.
  list(APPEND RBF_PY_TEST_ENV "LD_PRELOAD=${RBF_EXPAT_FIX}")
endif()

# rbf_python_test(<name> <script> [NO_PRELOAD] [REQUIRES class...] [ARGS ...] [LABELS ...])
# A test whose classes have not landed in the modules yet is not added.
function(rbf_python_test name script)
  cmake_parse_arguments(PARSE_ARGV 2 _t "NO_PRELOAD" "" "REQUIRES;ARGS;LABELS")
  set(_env "${RBF_PY_TEST_ENV}")
  if(_t_NO_PRELOAD)
    set(_env "${RBF_PY_TEST_ENV_NO_PRELOAD}")
  endif()
  foreach(_c IN LISTS _t_REQUIRES)
    if(NOT _c IN_LIST RBF_WRAPPED_CLASSES)
      return()
    endif()
  endforeach()
  set(_prefix)
  if("render" IN_LIST _t_LABELS)
    # Rendering tests: one rerun if the X server refused the connection (xretry.py).
    set(_prefix "${RBF_PYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/xretry.py")
  endif()
  add_test(NAME python.${name}
    COMMAND ${_prefix} "${RBF_PYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/${script}" ${_t_ARGS})
  set_tests_properties(python.${name} PROPERTIES LABELS "python;${_t_LABELS}" TIMEOUT 300
    SKIP_RETURN_CODE 125 ENVIRONMENT "${_env}")
endfunction()

rbf_python_test(Import TestImport.py ARGS ${RBF_WRAPPED_CLASSES})
rbf_python_test(Pipeline TestPipeline.py LABELS render
  REQUIRES vtkRBFOctreeFitter vtkRBFOctreeWriter vtkRBFOctreeReader vtkRBFOctreeSampler vtkRBFVolumeMapper)
rbf_python_test(BadInput TestBadInput.py
  REQUIRES vtkRBFOctreeFitter vtkRBFOctreeReader)
rbf_python_test(ExpatFix TestExpatFix.py NO_PRELOAD)
rbf_python_test(Example TestExample.py NO_PRELOAD LABELS render ARGS python
  REQUIRES vtkRBFOctreeFitter vtkRBFOctreeWriter vtkRBFOctreeReader vtkRBFVolumeMapper)

# The same package from ParaView's interpreter, and the paraview.simple example.
find_program(RBF_PVPYTHON pvpython)
find_program(RBF_PVBATCH pvbatch)
if(ParaView_FOUND AND RBF_PVBATCH AND RBF_PARAVIEW_PLUGIN_FILE AND RBF_PLUGIN_HAS_REPRESENTATION
    AND "vtkRBFOctreeFitter" IN_LIST RBF_WRAPPED_CLASSES)
  add_test(NAME paraview.Example
    COMMAND "${RBF_PYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/xretry.py"
      "${RBF_PYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/TestExample.py" paraview
      "${RBF_PVBATCH}")
  set_tests_properties(paraview.Example PROPERTIES LABELS "paraview;render" TIMEOUT 600
    SKIP_RETURN_CODE 125 RUN_SERIAL ON
    ENVIRONMENT "${RBF_PY_TEST_ENV_NO_PRELOAD};RBF_PARAVIEW_PLUGIN=${RBF_PARAVIEW_PLUGIN_FILE}")
endif()
if(ParaView_FOUND AND RBF_PVPYTHON)
  add_test(NAME python.ImportPvpython
    COMMAND "${RBF_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/TestImport.py" ${RBF_WRAPPED_CLASSES})
  set_tests_properties(python.ImportPvpython PROPERTIES LABELS "python;paraview" TIMEOUT 300
    SKIP_RETURN_CODE 125 ENVIRONMENT "${RBF_PY_TEST_ENV}")
endif()
