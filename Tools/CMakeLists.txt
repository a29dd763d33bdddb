if(TARGET RBFVolume::Filters)
  add_subdirectory(rbf)
endif()
