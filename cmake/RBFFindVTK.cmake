# Find VTK either from ParaView's SDK (ParaView 5.11 ships VTK 9.2) or as plain VTK (9.1+).
# ParaView first, so the plugin can be built; its bare find_package wants Qt, so ask only for
# the components used and find X11/GLEW before it (see Docs/Building.md).
set(_rbf_vtk_components
  CommonCore CommonDataModel CommonExecutionModel CommonMath CommonMisc CommonSystem
  IOCore IOImage IOXML IOLegacy ImagingCore FiltersCore ParallelCore
  RenderingCore RenderingVolume RenderingOpenGL2 RenderingVolumeOpenGL2 InteractionStyle
  TestingRendering IOImage)
set(ParaView_FOUND FALSE)
# VTK::Python's link interface names Python3::Module: that imported target must exist in this
# (top-level) scope before VTK's targets are imported, or generation fails on plain VTK 9.1.
if(RBF_WRAP_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS "/usr/bin/python3")
    set(Python3_EXECUTABLE "/usr/bin/python3" CACHE FILEPATH "Python that sees vtkmodules")
  endif()
  find_package(Python3 QUIET COMPONENTS Interpreter Development.Module)
endif()
if(NOT RBF_FORCE_PLAIN_VTK)
  find_package(X11 QUIET)
  find_package(GLEW QUIET)
  find_package(ParaView QUIET COMPONENTS RemotingCore RemotingServerManager RemotingViews
    VTKExtensionsCore)
endif()
if(ParaView_FOUND)
  message(STATUS "RBFVolume: building against ParaView ${ParaView_VERSION} (VTK ${VTK_VERSION})")
  find_package(VTK REQUIRED COMPONENTS ${_rbf_vtk_components})
else()
  find_package(VTK REQUIRED COMPONENTS ${_rbf_vtk_components})
  message(STATUS "RBFVolume: building against VTK ${VTK_VERSION}")
endif()
if(VTK_VERSION VERSION_LESS 9.1)
  message(FATAL_ERROR "RBFVolume needs VTK 9.1 or newer (found ${VTK_VERSION})")
endif()
