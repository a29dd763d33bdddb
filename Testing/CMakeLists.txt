# Each area of the project keeps its tests in its own folder with its own CMakeLists.txt.
# Labels: "core" (no VTK), "vtk", "render" (needs a display: run under xvfb-run),
# "python", "paraview", "gpu" (skips cleanly without an NVIDIA GPU), "tools" (the rbf
# command, Testing/Tools). Every test has at least one of them.
set(RBF_TEST_DATA_DIR "${CMAKE_SOURCE_DIR}/Data")
set(RBF_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
  "Optional folder of large benchmark volumes (tests using it skip when absent)")
file(GLOB _rbf_test_dirs LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(_d IN LISTS _rbf_test_dirs)
  if(IS_DIRECTORY "${_d}" AND EXISTS "${_d}/CMakeLists.txt")
    get_filename_component(_n "${_d}" NAME)
    if(NOT RBF_BUILD_VTK AND NOT _n STREQUAL "Core" AND NOT _n STREQUAL "Fuzz" AND NOT _n STREQUAL "GPU")
      continue()
    endif()
    add_subdirectory("${_d}")
  endif()
endforeach()
