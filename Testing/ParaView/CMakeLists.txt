# ParaView plugin tests (label "paraview"): pvpython and pvbatch in builtin mode, and a
# pvpython client of a pvserver that the test starts on loopback itself. They need a display:
# run ctest under xvfb-run (.ci/run does).
if(NOT ParaView_FOUND OR NOT TARGET RBFVolume OR NOT RBF_PYTHON_EXECUTABLE)
  return()
endif()
find_program(RBF_PVPYTHON pvpython)
find_program(RBF_PVBATCH pvbatch)
find_program(RBF_PVSERVER pvserver)
if(NOT RBF_PVPYTHON)
  return()
endif()

set(RBF_PV_TEST_OUT "${CMAKE_CURRENT_BINARY_DIR}/out")
file(MAKE_DIRECTORY "${RBF_PV_TEST_OUT}")
set(RBF_PV_TEST_ENV
  "RBF_PARAVIEW_PLUGIN=${RBF_PARAVIEW_PLUGIN_FILE}"
  "RBF_TEST_DATA_DIR=${RBF_TEST_DATA_DIR}"
  "RBF_TEST_OUTPUT_DIR=${RBF_PV_TEST_OUT}"
  "RBF_BASELINE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/Baseline")
if(RBF_EXPAT_FIX)
  # .vti files in Data/ cannot be read by VTK < 9.3 with Debian 12's expat without it.
  list(APPEND RBF_PV_TEST_ENV "LD_PRELOAD=${RBF_EXPAT_FIX}")
endif()

# The rendering tests need the representation, hence the mapper.
if(RBF_PLUGIN_HAS_REPRESENTATION AND "RBFOctreeFitter.xml" IN_LIST RBF_PLUGIN_XMLS
    AND "RBFOctreeReader.xml" IN_LIST RBF_PLUGIN_XMLS AND "RBFOctreeWriter.xml" IN_LIST RBF_PLUGIN_XMLS)
  # xretry.py: one rerun if the X server refused the connection.
  set(_retry "${RBF_PYTHON_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/Testing/Python/xretry.py")
  add_test(NAME paraview.pvpython
    COMMAND ${_retry} "${RBF_PVPYTHON}" --force-offscreen-rendering
      "${CMAKE_CURRENT_SOURCE_DIR}/TestPlugin.py" builtin pvpython)
  set(_rbf_pv_tests paraview.pvpython)
  if(RBF_PVBATCH)
    add_test(NAME paraview.pvbatch
      COMMAND ${_retry} "${RBF_PVBATCH}" "${CMAKE_CURRENT_SOURCE_DIR}/TestPlugin.py" builtin pvbatch)
    list(APPEND _rbf_pv_tests paraview.pvbatch)
  endif()
  if(RBF_PVSERVER)
    add_test(NAME paraview.ClientServer
      COMMAND "${RBF_PYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/TestClientServer.py"
        "${RBF_PVSERVER}" "${RBF_PVPYTHON}" client)
    list(APPEND _rbf_pv_tests paraview.ClientServer)
  endif()
  # They share no files (outputs are tagged) but each renders: keep them apart on 2 cores.
  set_tests_properties(${_rbf_pv_tests} PROPERTIES LABELS "paraview;render" TIMEOUT 600
    SKIP_RETURN_CODE 125 ENVIRONMENT "${RBF_PV_TEST_ENV}" RUN_SERIAL ON)
endif()

if("RBFOctreeFitter.xml" IN_LIST RBF_PLUGIN_XMLS AND "RBFOctreeReader.xml" IN_LIST RBF_PLUGIN_XMLS)
  add_test(NAME paraview.BadInput
    COMMAND "${RBF_PYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/RunExpect.py"
      "${RBF_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/TestBadInput.py")
  set_tests_properties(paraview.BadInput PROPERTIES LABELS "paraview" TIMEOUT 300
    ENVIRONMENT "${RBF_PV_TEST_ENV}")
endif()

# The install tree works on its own (PV_PLUGIN_PATH, PYTHONPATH); needs a complete build.
if(RBF_PLUGIN_HAS_REPRESENTATION AND RBF_PYTHON_SITE)
  add_test(NAME paraview.Installed
    COMMAND "${RBF_PYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/TestInstalled.py"
      "${CMAKE_COMMAND}" "${CMAKE_BINARY_DIR}" "${RBF_PVPYTHON}"
      "${CMAKE_INSTALL_LIBDIR}/${RBF_PARAVIEW_PLUGIN_SUBDIR}" "${RBF_PYTHON_SITE}")
  set_tests_properties(paraview.Installed PROPERTIES LABELS "paraview;python" TIMEOUT 600)
endif()
