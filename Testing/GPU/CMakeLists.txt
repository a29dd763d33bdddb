# GPU tests (label "gpu"): plain executables (no VTK) linking rbfcore's CUDA backend, one per
# Test*.cxx. Without a usable GPU they print "SKIP: <reason>" and exit 77, which ctest shows
# as skipped. Testing/GPU/pack-gpu-tests.sh packs them for a GPU machine without the SDK.
if(NOT RBF_ENABLE_CUDA)
  return()
endif()
file(GLOB _rbf_gpu_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx")
set(RBF_GPU_TEST_TARGETS "" CACHE INTERNAL "GPU test executables (for the pack script)")
set(_targets)
foreach(_src IN LISTS _rbf_gpu_tests)
  get_filename_component(_name "${_src}" NAME_WE)
  add_executable(gpu${_name} "${_src}")
  target_link_libraries(gpu${_name} PRIVATE rbfcore)
  target_include_directories(gpu${_name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}"
    "${CMAKE_CURRENT_SOURCE_DIR}/../Core")
  add_test(NAME gpu.${_name} COMMAND gpu${_name})
  set_tests_properties(gpu.${_name} PROPERTIES LABELS "gpu" TIMEOUT 600 SKIP_RETURN_CODE 77
    ENVIRONMENT "RBF_TEST_DATA_DIR=${RBF_TEST_DATA_DIR}")
  list(APPEND _targets gpu${_name})
endforeach()
add_custom_target(gpu-tests DEPENDS ${_targets})
