# Exported CMake package: find_package(RBFVolume) gives RBFVolume::Core (VTK-free) and, when
# built, the VTK modules RBFVolume::Filters and RBFVolume::Rendering.
include(CMakePackageConfigHelpers)
install(EXPORT RBFVolumeCore NAMESPACE RBFVolume:: DESTINATION "${RBF_INSTALL_CMAKE_DIR}"
  FILE RBFVolumeCoreTargets.cmake)
configure_package_config_file("${CMAKE_CURRENT_LIST_DIR}/RBFVolumeConfig.cmake.in"
  "${CMAKE_BINARY_DIR}/RBFVolumeConfig.cmake" INSTALL_DESTINATION "${RBF_INSTALL_CMAKE_DIR}")
write_basic_package_version_file("${CMAKE_BINARY_DIR}/RBFVolumeConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES "${CMAKE_BINARY_DIR}/RBFVolumeConfig.cmake"
  "${CMAKE_BINARY_DIR}/RBFVolumeConfigVersion.cmake" DESTINATION "${RBF_INSTALL_CMAKE_DIR}")
# Build-tree export of the core too: vtk_module_build's export() of the modules that link
# rbfcore fails at generate time unless rbfcore is exported from the build tree as well.
export(EXPORT RBFVolumeCore NAMESPACE RBFVolume:: FILE "${CMAKE_BINARY_DIR}/RBFVolumeCoreTargets.cmake")
