# VTK-level tests (label "vtk"): one executable per Test*.cxx, linked to the Filters module.
# They share the core tests' helpers (Check.h, HandBuilt.h) from Testing/Core.
file(GLOB _rbf_vtk_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx")
foreach(_src IN LISTS _rbf_vtk_tests)
  get_filename_component(_name "${_src}" NAME_WE)
  add_executable(vtk${_name} "${_src}")
  target_link_libraries(vtk${_name} PRIVATE RBFVolume::Filters rbfcore VTK::CommonCore
    VTK::CommonDataModel VTK::CommonExecutionModel VTK::IOXML VTK::IOImage VTK::ImagingCore)
  target_include_directories(vtk${_name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../Core")
  vtk_module_autoinit(TARGETS vtk${_name} MODULES VTK::CommonCore VTK::IOXML)
  add_test(NAME vtk.${_name} COMMAND vtk${_name} "${CMAKE_CURRENT_BINARY_DIR}/tmp")
  set_tests_properties(vtk.${_name} PROPERTIES LABELS "vtk" TIMEOUT 300
    ENVIRONMENT "RBF_TEST_DATA_DIR=${RBF_TEST_DATA_DIR}")
endforeach()
file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/tmp")
