# VTK-level tests of the fitter (label "vtk"): vtkRBFOctreeFitter (the `rbf fit` tests are in
# Testing/Tools). They share the core tests' helpers (Check.h, HandBuilt.h) from Testing/Core.
file(GLOB _rbf_fitter_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx")
foreach(_src IN LISTS _rbf_fitter_tests)
  get_filename_component(_name "${_src}" NAME_WE)
  add_executable(fitter${_name} "${_src}")
  target_link_libraries(fitter${_name} PRIVATE RBFVolume::Filters rbfcore VTK::CommonCore
    VTK::CommonDataModel VTK::CommonExecutionModel VTK::IOXML VTK::IOImage VTK::ImagingCore
    ${CMAKE_DL_LIBS})
  # ExpatWorkaround.h interposes XML_ParserCreate: the executable must export it.
  set_target_properties(fitter${_name} PROPERTIES ENABLE_EXPORTS ON)
  target_include_directories(fitter${_name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../Core")
  vtk_module_autoinit(TARGETS fitter${_name} MODULES VTK::CommonCore VTK::IOXML)
  set(_args "${CMAKE_CURRENT_BINARY_DIR}/tmp")
  if(TARGET rbf)
    list(APPEND _args "$<TARGET_FILE:rbf>")
  endif()
  add_test(NAME vtk.Fitter.${_name} COMMAND fitter${_name} ${_args})
  set_tests_properties(vtk.Fitter.${_name} PROPERTIES LABELS "vtk" TIMEOUT 600
    ENVIRONMENT "RBF_TEST_DATA_DIR=${RBF_TEST_DATA_DIR}")
endforeach()
file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/tmp")
