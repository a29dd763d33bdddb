# The `rbf` command-line tool. Each subcommand lives in its own Command*.cxx and registers
# itself (see Command.h), so subcommands are added without touching the others.
file(GLOB _rbf_tool_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cxx")
add_executable(rbf ${_rbf_tool_sources})
target_link_libraries(rbf PRIVATE RBFVolume::Filters rbfcore)
if(TARGET RBFVolume::Rendering)
  target_link_libraries(rbf PRIVATE RBFVolume::Rendering VTK::RenderingCore VTK::RenderingVolume
    VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle)
  target_compile_definitions(rbf PRIVATE RBF_TOOL_HAVE_RENDERING=1)
endif()
target_link_libraries(rbf PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOImage
  VTK::IOLegacy VTK::ImagingCore)
# Main.cxx interposes expat's parser creation (Filters/RBFExpatWorkaround.h): the definitions
# must be in the tool's dynamic symbol table.
set_target_properties(rbf PROPERTIES ENABLE_EXPORTS ON)
target_link_libraries(rbf PRIVATE ${CMAKE_DL_LIBS})
vtk_module_autoinit(TARGETS rbf MODULES VTK::CommonCore VTK::RenderingOpenGL2
  VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle)
install(TARGETS rbf RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
