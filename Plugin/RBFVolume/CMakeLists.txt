# One server-manager XML per wrapped class, each added once its class exists in the modules
# (the plugin grows with the Filters and Rendering modules).
set(_rbf_xml)
foreach(_pair
    "vtkRBFOctreeFitter:RBFOctreeFitter.xml"
    "vtkRBFOctreeReader:RBFOctreeReader.xml"
    "vtkRBFOctreeWriter:RBFOctreeWriter.xml"
    "vtkRBFOctreeSampler:RBFOctreeSampler.xml"
    "vtkRBFParallelOctreeReader:RBFParallelOctreeReader.xml"
    "vtkRBFParallelOctreeWriter:RBFParallelOctreeWriter.xml")
  string(REPLACE ":" ";" _pair "${_pair}")
  list(GET _pair 0 _class)
  list(GET _pair 1 _file)
  if(EXISTS "${PROJECT_SOURCE_DIR}/Filters/${_class}.cxx")
    list(APPEND _rbf_xml "${_file}")
  endif()
endforeach()
# Re-run CMake when a class file appears or goes.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/Filters")
set(_rbf_modules RBFVolume::Filters)
if(RBF_PLUGIN_HAS_REPRESENTATION)
  list(APPEND _rbf_xml RBFVolumeRepresentation.xml)
  list(APPEND _rbf_modules ${_rbf_plugin_extra_modules})
endif()
set(RBF_PLUGIN_XMLS "${_rbf_xml}" CACHE INTERNAL "")

# XML_DOCUMENTATION needs Qt's help tools (not installed with the SDK's non-Qt components).
paraview_add_plugin(RBFVolume
  VERSION "${PROJECT_VERSION}"
  MODULES ${_rbf_modules}
  SERVER_MANAGER_XML ${_rbf_xml}
  XML_DOCUMENTATION OFF)
