vtk_module_add_module(RBFVolume::ParaViewRepresentation
  CLASSES vtkRBFVolumeRepresentation
  # vtk_module_add_module has no PRIVATE_SOURCES: SOURCES are private
  SOURCES Private/ExpatFixOnLoad.cxx)
vtk_module_link(RBFVolume::ParaViewRepresentation PRIVATE ${CMAKE_DL_LIBS})
