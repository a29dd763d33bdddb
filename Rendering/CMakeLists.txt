# One class per vtk*.h/.cxx pair; the list is globbed so classes can be added independently.
file(GLOB _rbf_rendering_headers RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/vtk*.h")
set(classes)
foreach(_h IN LISTS _rbf_rendering_headers)
  get_filename_component(_c "${_h}" NAME_WE)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${_c}.cxx")
    list(APPEND classes "${_c}")
  endif()
endforeach()
file(GLOB _rbf_rendering_private RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/Private/*.cxx")
vtk_module_add_module(RBFVolume::Rendering
  CLASSES ${classes}
  SOURCES ${_rbf_rendering_private}) # vtk_module_add_module has no PRIVATE_SOURCES: SOURCES are private
vtk_module_link(RBFVolume::Rendering PUBLIC rbfcore)
