# Tests of the `rbf` command-line tool (label "tools", and "vtk": the tool is built on the VTK
# modules). Each runs the tool as a user would: argv[1] a scratch folder, argv[2] the tool.
# They share the core tests' helpers (Check.h, HandBuilt.h) from Testing/Core and the
# rendering tests' synthetic volume (RenderTestUtil.h).
if(NOT TARGET rbf)
  return()
endif()
set(_rbf_tools_tmp "${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY "${_rbf_tools_tmp}")

# name: source, extra labels
set(_rbf_tool_tests
  "Tool:TestTool:"
  "FitCommand:TestFitCommand:")
if(TARGET RBFVolume::Rendering)
  list(APPEND _rbf_tool_tests "RenderCommand:TestRenderCommand:render"
    "ParallelCommands:TestParallelCommands:render")
endif()
foreach(_entry IN LISTS _rbf_tool_tests)
  string(REPLACE ":" ";" _parts "${_entry}")
  list(GET _parts 0 _name)
  list(GET _parts 1 _src)
  list(LENGTH _parts _n)
  set(_labels "tools;vtk")
  if(_n GREATER 2)
    list(GET _parts 2 _extra)
    if(_extra)
      list(APPEND _labels "${_extra}")
    endif()
  endif()
  add_executable(tools${_src} "${_src}.cxx")
  target_link_libraries(tools${_src} PRIVATE RBFVolume::Filters rbfcore VTK::CommonCore
    VTK::CommonDataModel VTK::CommonExecutionModel VTK::IOXML VTK::IOImage VTK::ImagingCore
    ${CMAKE_DL_LIBS})
  target_include_directories(tools${_src} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../Core"
    "${CMAKE_CURRENT_SOURCE_DIR}/../Rendering")
  if(_src STREQUAL "TestRenderCommand")
    target_link_libraries(tools${_src} PRIVATE RBFVolume::Rendering)
  endif()
  # TestFitCommand writes .vti files the tool must read back (Filters/RBFExpatWorkaround.h).
  set_target_properties(tools${_src} PROPERTIES ENABLE_EXPORTS ON)
  vtk_module_autoinit(TARGETS tools${_src} MODULES VTK::CommonCore VTK::IOXML)
  file(MAKE_DIRECTORY "${_rbf_tools_tmp}/${_name}")
  add_test(NAME tools.${_name} COMMAND tools${_src} "${_rbf_tools_tmp}/${_name}" $<TARGET_FILE:rbf>)
  set_tests_properties(tools.${_name} PROPERTIES LABELS "${_labels}" TIMEOUT 600
    ENVIRONMENT "RBF_TEST_DATA_DIR=${RBF_TEST_DATA_DIR}")
endforeach()
