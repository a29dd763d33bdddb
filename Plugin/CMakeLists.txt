# The ParaView plugin "RBFVolume": the filters (fit, read, write) and, when the Rendering
# module is built, the "RBF Volume" representation of the octree (vtkHyperTreeGrid) output.
#
# Layout: the representation class is a VTK module of its own (Representation/vtk.module,
# it needs ParaView's RemotingViews, which plain VTK builds do not have); the plugin itself
# lives in RBFVolume/ (paraview.plugin + paraview_add_plugin). Both are driven from here
# because VTK's and ParaView's scanners add_subdirectory() the folder holding each
# vtk.module / paraview.plugin, which cannot be the calling folder itself.

set(RBF_PLUGIN_HAS_REPRESENTATION OFF)
set(_rbf_plugin_extra_modules)
# The representation needs the mapper (RBFVolume::Rendering); -DRBF_PLUGIN_REPRESENTATION_READY=OFF
# builds the plugin with the filters only.
if(NOT DEFINED RBF_PLUGIN_REPRESENTATION_READY)
  set(RBF_PLUGIN_REPRESENTATION_READY ON)
endif()
if(TARGET RBFVolume::Rendering AND RBF_PLUGIN_REPRESENTATION_READY)
  vtk_module_scan(
    MODULE_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Representation/vtk.module"
    REQUEST_MODULES RBFVolume::ParaViewRepresentation
    PROVIDES_MODULES _rbf_pv_modules
    ENABLE_TESTS OFF)
  vtk_module_build(
    MODULES ${_rbf_pv_modules}
    PACKAGE RBFVolumeParaView
    INSTALL_EXPORT RBFVolumeParaView
    ARCHIVE_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
    HEADERS_DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/rbfvolume"
    CMAKE_DESTINATION "${RBF_INSTALL_CMAKE_DIR}"
    VERSION "${PROJECT_VERSION}"
    SOVERSION "1")
  set(RBF_PLUGIN_HAS_REPRESENTATION ON)
  set(_rbf_plugin_extra_modules RBFVolume::Rendering RBFVolume::ParaViewRepresentation)
endif()

# Installed as <prefix>/lib/paraview-X.Y/plugins/RBFVolume/RBFVolume.so, the layout ParaView
# itself uses, so PV_PLUGIN_PATH=<prefix>/lib/paraview-X.Y/plugins/RBFVolume (or Tools > Manage
# Plugins > Load New) finds it; ADD_INSTALL_RPATHS lets it find libRBFVolume*.so in <prefix>/lib.
set(RBF_PARAVIEW_PLUGIN_SUBDIR "paraview-${ParaView_VERSION_MAJOR}.${ParaView_VERSION_MINOR}/plugins"
  CACHE INTERNAL "")
paraview_plugin_scan(
  PLUGIN_FILES "${CMAKE_CURRENT_SOURCE_DIR}/RBFVolume/paraview.plugin"
  PROVIDES_PLUGINS _rbf_plugins
  ENABLE_BY_DEFAULT ON
  HIDE_PLUGINS_FROM_CACHE ON)
list(APPEND CMAKE_INSTALL_RPATH "$ORIGIN/../../..")
paraview_plugin_build(
  PLUGINS ${_rbf_plugins}
  TARGET RBFVolumeParaViewPlugins
  RUNTIME_DESTINATION "${CMAKE_INSTALL_BINDIR}"
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  LIBRARY_SUBDIRECTORY "${RBF_PARAVIEW_PLUGIN_SUBDIR}"
  PLUGINS_FILE_NAME "rbfvolume.plugins.xml"
  INSTALL_EXPORT RBFVolumeParaViewPlugin
  CMAKE_DESTINATION "${RBF_INSTALL_CMAKE_DIR}"
  ADD_INSTALL_RPATHS ON)

# Where tests find the built plugin.
set(RBF_PARAVIEW_PLUGIN_FILE
  "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/${RBF_PARAVIEW_PLUGIN_SUBDIR}/RBFVolume/RBFVolume.so"
  CACHE INTERNAL "")
set(RBF_PLUGIN_HAS_REPRESENTATION ${RBF_PLUGIN_HAS_REPRESENTATION} CACHE INTERNAL "")
