vtk_module_add_module(RBFVolume::ParaViewRepresentation
  CLASSES vtkRBFVolumeRepresentation
  SOURCES Private/ExpatFixOnLoad.cxx) # vtk_module_add_module has no PRIVATE_SOURCES: SOURCES are private
vtk_module_link(RBFVolume::ParaViewRepresentation PRIVATE ${CMAKE_DL_LIBS})
