# Core unit tests: plain executables (no VTK), one per Test*.cxx; also built under the
# sanitizers by .ci/run (-DRBF_BUILD_VTK=OFF).
file(GLOB _rbf_core_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx")
foreach(_src IN LISTS _rbf_core_tests)
  get_filename_component(_name "${_src}" NAME_WE)
  add_executable(core${_name} "${_src}")
  target_link_libraries(core${_name} PRIVATE rbfcore)
  target_include_directories(core${_name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  add_test(NAME core.${_name} COMMAND core${_name})
  # Generous: .ci/run also runs these in a Debug build under ASan/UBSan, where the fit tests
  # take minutes on a 2-core machine.
  set_tests_properties(core.${_name} PROPERTIES LABELS "core" TIMEOUT 1800
    ENVIRONMENT "RBF_TEST_DATA_DIR=${RBF_TEST_DATA_DIR}")
endforeach()

# The skip-grid section's layout test decodes the payload with liblzma itself.
target_link_libraries(coreTestSkipGridFile PRIVATE LibLZMA::LibLZMA)

# The fast evaluation's value budget reads Data/headsq.vti (zlib-compressed appended data).
find_package(ZLIB QUIET)
if(ZLIB_FOUND)
  target_link_libraries(coreTestFastEvaluate PRIVATE ZLIB::ZLIB)
  target_compile_definitions(coreTestFastEvaluate PRIVATE RBF_TEST_HAVE_ZLIB=1)
endif()
