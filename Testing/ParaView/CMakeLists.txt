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

# Parallel rendering: mpirun -np N pvbatch against one rank (ordered compositing, no seams).
# The pieces are fitted per rank inside the script through the rbfvolume Python package.
find_program(RBF_MPIRUN NAMES mpirun mpiexec)
if(RBF_PLUGIN_HAS_REPRESENTATION AND RBF_PVBATCH AND RBF_MPIRUN AND RBF_PYTHON_SITE
    AND TARGET RBFVolume::PythonModules)
  set(_rbf_mpi_env ${RBF_PV_TEST_ENV}
    # OpenMPI refuses to start as root (CI containers) without both.
    "OMPI_ALLOW_RUN_AS_ROOT=1" "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1"
    # One OpenMP thread per rank: N ranks share the 2 cores.
    "OMP_NUM_THREADS=1"
    "PYTHONPATH=${CMAKE_BINARY_DIR}/${RBF_PYTHON_SITE}")
  set(_retry "${RBF_PYTHON_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/Testing/Python/xretry.py")
  # The camera has the whole volume in view (silhouettes and the shared faces' ends count).
  # "whole": every rank holds the octree of the whole volume and renders its box only, so the
  # images may differ by the rendering and the compositing alone (measured 65.4 dB / 2/255 at
  # 2 ranks, 62.3 dB / 3/255 at 4): issue 32's 45 dB, 8/255 along the boundaries ("whole2":
  # two pieces per rank, ordered within the rank too). "pieces": RBF Octree Fit on N ranks
  # fits the octree of the whole volume together (Docs/Fitting.md "Pieces and streaming"):
  # inside its box each rank's function is the 1-rank fit's, so again only the rendering and
  # the compositing differ (measured 65.4 dB / 2/255 at 2 ranks, 62.3 dB / 3/255 at 4).
  # name|mode|min PSNR|max band|rank counts
  set(_rbf_mpi_cases "Compositing|whole|45|8|2 4" "Partitions|whole2|45|8|1 2"
    "Pieces|pieces|45|8|2 4")
  if(RBF_PVSERVER)
    # A pvpython client of mpirun -np 2 pvserver on loopback: connect, fit, show, screenshot.
    list(APPEND _rbf_mpi_cases "ClientServer|pieces@server|45|8|2")
  endif()
  foreach(_case IN LISTS _rbf_mpi_cases)
    string(REPLACE "|" ";" _case "${_case}")
    list(GET _case 0 _name)
    list(GET _case 1 _mode)
    list(GET _case 2 _psnr)
    list(GET _case 3 _band)
    list(GET _case 4 _counts)
    string(REPLACE " " ";" _counts "${_counts}")
    add_test(NAME paraview.MPI.${_name}
      COMMAND ${_retry} "${RBF_PYTHON_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/TestParallel.py"
        "${RBF_MPIRUN}" "${RBF_PVBATCH}" ${_mode} ${_psnr} ${_band} ${_counts})
    set_tests_properties(paraview.MPI.${_name} PROPERTIES LABELS "paraview;render;mpi"
      TIMEOUT 600 SKIP_RETURN_CODE 125 ENVIRONMENT "${_rbf_mpi_env}" RUN_SERIAL ON)
  endforeach()
  # Benchmarks/MPIBenchmark.py end to end on a tiny volume (1 and 2 ranks, 2 projected
  # pieces): it exits non-zero unless every rank took part and every per-rank figure was
  # found (Docs/ParaView.md, "Benchmark", has the real command; no timing is checked here).
  add_test(NAME paraview.MPI.Benchmark
    COMMAND ${_retry} "${RBF_PYTHON_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/Benchmarks/MPIBenchmark.py"
      --plugin "${RBF_PARAVIEW_PLUGIN_FILE}" --size 24 --ranks "1 2" --image 64 --frames 1
      --project 2 --mpirun "${RBF_MPIRUN}" --pvbatch "${RBF_PVBATCH}"
      --scratch "${RBF_PV_TEST_OUT}")
  set_tests_properties(paraview.MPI.Benchmark PROPERTIES LABELS "paraview;render;mpi"
    TIMEOUT 300 ENVIRONMENT "${_rbf_mpi_env}" RUN_SERIAL ON)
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
