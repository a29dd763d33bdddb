# rbfcore: the VTK-free core (namespace rbf): octree, evaluator, bounds, file format, fitter,
# ray-cast kernels and the CPU/CUDA dispatch. Sources are globbed so each part can grow
# without touching this file.
file(GLOB _rbf_core_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cxx")
file(GLOB _rbf_core_headers CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/include/rbf/*.h")
add_library(rbfcore ${_rbf_core_sources} ${_rbf_core_headers})
add_library(RBFVolume::Core ALIAS rbfcore)
set_target_properties(rbfcore PROPERTIES EXPORT_NAME Core OUTPUT_NAME RBFVolumeCore
  VERSION ${PROJECT_VERSION} SOVERSION 1)
target_include_directories(rbfcore PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/rbfvolume>)
target_link_libraries(rbfcore PUBLIC OpenMP::OpenMP_CXX)
# xz for the .rbf file's skip-grid section (FileFormatGrid.cxx; found at the top level).
target_link_libraries(rbfcore PRIVATE LibLZMA::LibLZMA)
# A second copy of the CPU ray caster for CPUs with AVX2, picked at run time (RenderCPU.cxx):
# -fno-weak keeps its template instances out of the baseline copy's way (RenderCPUAVX2.cxx);
# without FMA (-mno-fma, contraction off) it computes the baseline's bits.
option(RBF_CPU_AVX2 "Build the AVX2 copy of the CPU ray caster (x86-64, GCC)" ON)
if(RBF_CPU_AVX2 AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND
    CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/src/RenderCPUAVX2.cxx" PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mno-fma;-ffp-contract=off;-fno-weak"
    COMPILE_DEFINITIONS RBF_BUILD_AVX2_TILES=1)
endif()
if(TARGET glm::glm)
  target_link_libraries(rbfcore PRIVATE glm::glm)
endif()

if(RBF_ENABLE_CUDA)
  file(GLOB _rbf_cuda_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/cuda/*.cu")
  if(_rbf_cuda_sources)
    target_sources(rbfcore PRIVATE ${_rbf_cuda_sources})
    set_target_properties(rbfcore PROPERTIES CUDA_SEPARABLE_COMPILATION OFF
      CUDA_RUNTIME_LIBRARY Shared)
    target_compile_options(rbfcore PRIVATE
      $<$<COMPILE_LANGUAGE:CUDA>:-diag-suppress=20012 --expt-relaxed-constexpr -lineinfo>)
    target_link_libraries(rbfcore PUBLIC CUDA::cudart)
    # The ray caster only: approximate exp/divisions/pow on the SFU for the evaluation and
    # the shading, while the ray geometry and the lattice decisions stay IEEE (divRn/sqrtRn,
    # HostDevice.h): 18-27 % faster frames on an H200, with the GPU tests' scenes within
    # 2.6e-6 of the CPU backend as with OFF (Docs/CUDA.md). The sampler (CudaDevice.cu) stays IEEE either way: it is
    # the CPU sampler's function on a lattice.
    option(RBF_CUDA_FAST_MATH "Compile the CUDA ray caster with -use_fast_math" ON)
    if(RBF_CUDA_FAST_MATH)
      set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/cuda/CudaRender.cu"
        "${CMAKE_CURRENT_SOURCE_DIR}/cuda/CudaWavefront.cu"
        "${CMAKE_CURRENT_SOURCE_DIR}/cuda/CudaRenderPoints.cu"
        PROPERTIES COMPILE_OPTIONS "-use_fast_math")
    endif()
  endif()
  # The hardware exp2 for the Gaussians of the ray caster and the sampler (rbf::gaussExp in
  # GaussExp.h): 3-4 % on the target frames of an H100; off by default because the GPU unit
  # tests' error bounds are stated for the IEEE exponential (Docs/CUDA.md).
  option(RBF_CUDA_FAST_EXP "Evaluate the Gaussians with the GPU's hardware exp2 (__expf)" OFF)
  if(RBF_CUDA_FAST_EXP)
    target_compile_options(rbfcore PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-DRBF_CUDA_FAST_EXP>)
  endif()
  target_compile_definitions(rbfcore PUBLIC RBF_HAVE_CUDA=1)
endif()
configure_file(include/rbf/Config.h.in include/rbf/Config.h @ONLY)

install(TARGETS rbfcore EXPORT RBFVolumeCore
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${_rbf_core_headers} "${CMAKE_CURRENT_BINARY_DIR}/include/rbf/Config.h"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rbfvolume/rbf)
