# librbf_expat_reparse_fix.so: see ExpatReparseFix.c. Built wherever expat's headers are found
# and VTK is older than 9.3 (newer VTKs fix the problem themselves).
find_package(EXPAT QUIET)
if(EXPAT_FOUND AND VTK_VERSION VERSION_LESS 9.3)
  add_library(rbf_expat_reparse_fix SHARED ExpatReparseFix.c)
  target_include_directories(rbf_expat_reparse_fix PRIVATE ${EXPAT_INCLUDE_DIRS})
  # Deliberately not linked to expat: the preload must resolve the real functions with
  # RTLD_NEXT in whatever expat the program loads.
  target_link_libraries(rbf_expat_reparse_fix PRIVATE ${CMAKE_DL_LIBS})
  install(TARGETS rbf_expat_reparse_fix LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}")
  set(RBF_EXPAT_FIX "$<TARGET_FILE:rbf_expat_reparse_fix>" CACHE INTERNAL "")
else()
  set(RBF_EXPAT_FIX "" CACHE INTERNAL "")
endif()
