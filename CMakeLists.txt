cmake_minimum_required(VERSION 3.16)
project(RBFVolume VERSION 0.1.0 LANGUAGES C CXX)

# Choices a user can change; defaults are what a VTK/ParaView user expects.
option(BUILD_SHARED_LIBS "Build shared libraries (needed for Python wrapping and plugins)" ON)
option(BUILD_TESTING "Build the tests" ON)
option(RBF_BUILD_VTK "Build the VTK modules, the rbf tool and the plugin (OFF: core library only)" ON)
option(RBF_BUILD_PLUGIN "Build the ParaView plugin when ParaView is found" ON)
option(RBF_WRAP_PYTHON "Wrap the VTK classes for Python" ON)
option(RBF_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(RBF_ENABLE_FUZZING "Build libFuzzer targets (needs clang)" OFF)

include(CheckLanguage)
check_language(CUDA)
if(CMAKE_CUDA_COMPILER)
  set(_rbf_cuda_default ON)
else()
  set(_rbf_cuda_default OFF)
endif()
option(RBF_ENABLE_CUDA "Build the CUDA ray-cast backend (default ON when nvcc is found)" ${_rbf_cuda_default})

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

if(RBF_ENABLE_CUDA)
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
    # sm_90 machine code (H100/H200) plus compute_90 PTX for newer GPUs.
    set(CMAKE_CUDA_ARCHITECTURES "90-real;90-virtual")
  endif()
  enable_language(CUDA)
  set(CMAKE_CUDA_STANDARD 17)
  set(CMAKE_CUDA_STANDARD_REQUIRED ON)
  find_package(CUDAToolkit REQUIRED)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
# xz (Debian's liblzma-dev, which VTK's own build uses too) for the .rbf file's skip-grid
# section.
find_package(LibLZMA REQUIRED)
find_package(glm QUIET CONFIG)

include(GNUInstallDirs)
set(RBF_INSTALL_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/RBFVolume")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")

if(BUILD_TESTING)
  enable_testing()
  include(CTest)
endif()

add_subdirectory(Core)

if(RBF_BUILD_VTK)
  include(cmake/RBFFindVTK.cmake)
  # A module is built only once it holds a class (the modules grow issue by issue).
  set(_rbf_module_files)
  set(_rbf_requested)
  foreach(_m Filters Rendering)
    file(GLOB _has "${CMAKE_CURRENT_SOURCE_DIR}/${_m}/vtk*.cxx")
    if(_has)
      list(APPEND _rbf_module_files "${CMAKE_CURRENT_SOURCE_DIR}/${_m}/vtk.module")
      list(APPEND _rbf_requested "RBFVolume::${_m}")
    endif()
  endforeach()
  if(NOT _rbf_module_files)
    message(FATAL_ERROR "RBFVolume: no VTK module has classes yet")
  endif()
  vtk_module_scan(
    MODULE_FILES ${_rbf_module_files}
    REQUEST_MODULES ${_rbf_requested}
    PROVIDES_MODULES rbf_modules
    ENABLE_TESTS OFF)
  vtk_module_build(
    MODULES ${rbf_modules}
    INSTALL_EXPORT RBFVolume
    ARCHIVE_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
    HEADERS_DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/rbfvolume"
    CMAKE_DESTINATION "${RBF_INSTALL_CMAKE_DIR}"
    LICENSE_DESTINATION "${CMAKE_INSTALL_DATAROOTDIR}/licenses/RBFVolume"
    VERSION "${PROJECT_VERSION}"
    SOVERSION "1")
  if(RBF_WRAP_PYTHON AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/Python/CMakeLists.txt")
    add_subdirectory(Python)
  endif()
  add_subdirectory(Tools)
  if(RBF_BUILD_PLUGIN AND ParaView_FOUND AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/Plugin/CMakeLists.txt")
    add_subdirectory(Plugin)
  endif()
  if(RBF_BUILD_BENCHMARKS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/Benchmarks/CMakeLists.txt")
    add_subdirectory(Benchmarks)
  endif()
elseif(RBF_ENABLE_CUDA AND RBF_BUILD_BENCHMARKS)
  # Without VTK only the VTK-free CUDA benchmark (what Testing/GPU/pack-gpu-tests.sh packs
  # for a GPU machine with no SDK): the other benchmarks read .vti or drive VTK mappers.
  include(Benchmarks/CudaBenchmark.cmake)
endif()

if(BUILD_TESTING)
  add_subdirectory(Testing)
endif()

include(cmake/RBFPackage.cmake)
