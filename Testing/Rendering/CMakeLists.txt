# Rendering tests (labels vtk;render: they open a window, run them under xvfb-run).
# Image regression uses vtkTesting with an explicit -V baseline from Data/Baseline (no
# ExternalData needed); every scene also has a numeric check against VTK's own ray caster.
if(NOT TARGET RBFVolume::Rendering)
  return()
endif()
set(_rbf_render_libs RBFVolume::Rendering RBFVolume::Filters rbfcore VTK::CommonCore
  VTK::CommonDataModel VTK::CommonSystem
  VTK::FiltersCore VTK::FiltersSources VTK::IOXML VTK::IOImage VTK::RenderingCore
  VTK::RenderingVolume VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::TestingRendering
  VTK::InteractionStyle)
set(_rbf_baselines "${CMAKE_CURRENT_SOURCE_DIR}/Data/Baseline")
set(_rbf_render_tmp "${CMAKE_CURRENT_BINARY_DIR}/tmp")
file(MAKE_DIRECTORY "${_rbf_render_tmp}")

file(GLOB _rbf_render_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cxx")
foreach(_src IN LISTS _rbf_render_tests)
  get_filename_component(_name "${_src}" NAME_WE)
  add_executable(render${_name} "${_src}")
  target_link_libraries(render${_name} PRIVATE ${_rbf_render_libs})
  target_include_directories(render${_name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}"
    "${CMAKE_CURRENT_SOURCE_DIR}/../Core" "${CMAKE_CURRENT_SOURCE_DIR}/../Filters")
  # RBFExpatWorkaround.h (TestRBFOracle) interposes XML_ParserCreate: the executable must
  # export it.
  set_target_properties(render${_name} PROPERTIES ENABLE_EXPORTS ON)
  target_link_libraries(render${_name} PRIVATE ${CMAKE_DL_LIBS})
  vtk_module_autoinit(TARGETS render${_name} MODULES VTK::RenderingOpenGL2
    VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle VTK::IOXML)
endforeach()

# One ctest per scene of TestRBFVolumeMapper.
foreach(_scene Composite CompositeShade MIP MinIP Isosurface Blend1 Blend4 Blend8 LODOn LODOff
    Cropping Clipping Geometry Perspective Parallel)
  add_test(NAME render.Mapper${_scene}
    COMMAND renderTestRBFVolumeMapper ${_scene} -V "${_rbf_baselines}/Mapper${_scene}.png"
      -T "${_rbf_render_tmp}")
  set_tests_properties(render.Mapper${_scene} PROPERTIES LABELS "vtk;render" TIMEOUT 300)
endforeach()

foreach(_t Oracle Invariance)
  if(TARGET renderTestRBF${_t})
    add_test(NAME render.${_t} COMMAND renderTestRBF${_t} "${RBF_TEST_DATA_DIR}" -T "${_rbf_render_tmp}")
    set_tests_properties(render.${_t} PROPERTIES LABELS "vtk;render" TIMEOUT 600
      SKIP_RETURN_CODE 125)
  endif()
endforeach()

# The blend count's defaults and validation in the fitter, sampler and mapper (no display).
add_test(NAME render.BlendSetting COMMAND renderTestBlendSetting)
set_tests_properties(render.BlendSetting PROPERTIES LABELS "vtk;render" TIMEOUT 60)
# Image input is refused with a message naming the fitter; scene records on request.
file(MAKE_DIRECTORY "${_rbf_render_tmp}/input")
add_test(NAME render.MapperInput COMMAND renderTestMapperInput "${_rbf_render_tmp}/input")
set_tests_properties(render.MapperInput PROPERTIES LABELS "vtk;render" TIMEOUT 300)
# Render() shows each ray unresampled: the window equals RenderToImage.
add_test(NAME render.MapperDisplay COMMAND renderTestMapperDisplay)
set_tests_properties(render.MapperDisplay PROPERTIES LABELS "vtk;render" TIMEOUT 120)
# Two RBF volumes in one renderer: removing one leaves the other's frames as they were.
add_test(NAME render.TwoVolumes COMMAND renderTestTwoVolumes)
set_tests_properties(render.TwoVolumes PROPERTIES LABELS "vtk;render" TIMEOUT 300)
# The fitter's skip grid through the writer, the reader and the mapper (no display).
add_test(NAME render.StoredSkipGrid COMMAND renderTestStoredSkipGrid "${_rbf_render_tmp}")
set_tests_properties(render.StoredSkipGrid PROPERTIES LABELS "vtk;render" TIMEOUT 300)
