# Benchmark programs printing tables (never timed tests). One executable per entry; add
# yours to the list. RBF_BENCH_DATA_DIR is the default folder of the large volumes.
set(_rbf_benchmarks
  FitBenchmark
  FormatBenchmark
)
foreach(_b IN LISTS _rbf_benchmarks)
  add_executable(${_b} ${_b}.cxx)
  target_link_libraries(${_b} PRIVATE rbfcore VTK::CommonCore VTK::CommonDataModel VTK::IOXML
    VTK::IOImage VTK::ImagingCore)
  target_compile_definitions(${_b} PRIVATE RBF_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
endforeach()

# Skip grid build time and size of fitted octrees (VTK-free); Docs/Rendering.md has the table.
add_executable(SkipGridBenchmark SkipGridBenchmark.cxx)
target_link_libraries(SkipGridBenchmark PRIVATE rbfcore)
# The file's skip-grid section: load time with and without it, and its codecs' bytes.
find_package(ZLIB REQUIRED)
add_executable(SkipGridFileBenchmark SkipGridFileBenchmark.cxx)
target_link_libraries(SkipGridFileBenchmark PRIVATE rbfcore LibLZMA::LibLZMA ZLIB::ZLIB)
# Render-time memory and CPU frame time of the 32-byte and the compact node forms
# (VTK-free); Docs/Rendering.md, "Render-time memory", has the table.
add_executable(CompactRenderBenchmark CompactRenderBenchmark.cxx)
target_link_libraries(CompactRenderBenchmark PRIVATE rbfcore)

# CUDA ray caster (VTK-free: links only rbfcore, so the GPU pack needs no VTK libraries);
# Docs/CUDA.md has the command lines and the table.
if(RBF_ENABLE_CUDA)
  include(CudaBenchmark.cmake)
endif()
# FitBenchmark reads .vti with VTK 9.1/9.2 on Debian 12: see Filters/RBFExpatWorkaround.h
# (a header of the Filters module, whose include directory FitBenchmark only needs).
set_target_properties(FitBenchmark PROPERTIES ENABLE_EXPORTS ON)
target_link_libraries(FitBenchmark PRIVATE ${CMAKE_DL_LIBS})
target_include_directories(FitBenchmark PRIVATE "${CMAKE_SOURCE_DIR}/Filters")
# FormatBenchmark: .rbf reader/writer, HTG conversion and vtkRBFOctreeSampler throughput.
target_link_libraries(FormatBenchmark PRIVATE RBFVolume::Filters)
# RenderBenchmark: vtkRBFVolumeMapper (CPU) vs vtkFixedPointVolumeRayCastMapper, paper Tables
# 3/4 (needs a display: xvfb-run). Docs/Rendering.md has the command line and the table.
if(TARGET RBFVolume::Rendering)
  add_executable(RenderBenchmark RenderBenchmark.cxx)
  target_link_libraries(RenderBenchmark PRIVATE RBFVolume::Rendering RBFVolume::Filters rbfcore
    VTK::CommonCore VTK::CommonDataModel VTK::CommonSystem VTK::IOXML VTK::RenderingCore
    VTK::RenderingVolume VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle
    ${CMAKE_DL_LIBS})
  target_compile_definitions(RenderBenchmark PRIVATE RBF_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
  set_target_properties(RenderBenchmark PROPERTIES ENABLE_EXPORTS ON)
  vtk_module_autoinit(TARGETS RenderBenchmark MODULES VTK::RenderingOpenGL2
    VTK::RenderingVolumeOpenGL2 VTK::InteractionStyle)
  # QualityBenchmark: PSNR of the sampled grid and of the direct render (each shading normal)
  # against vtkFixedPointVolumeRayCastMapper on the raw volume (Docs/Rendering.md, "Shading
  # normals"; needs a display: xvfb-run).
  add_executable(QualityBenchmark QualityBenchmark.cxx)
  target_link_libraries(QualityBenchmark PRIVATE RBFVolume::Rendering RBFVolume::Filters rbfcore
    VTK::CommonCore VTK::CommonDataModel VTK::CommonSystem VTK::IOXML VTK::IOImage VTK::RenderingCore
    VTK::RenderingVolume VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2 ${CMAKE_DL_LIBS})
  target_compile_definitions(QualityBenchmark PRIVATE RBF_BENCH_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
  set_target_properties(QualityBenchmark PROPERTIES ENABLE_EXPORTS ON)
  vtk_module_autoinit(TARGETS QualityBenchmark MODULES VTK::RenderingOpenGL2
    VTK::RenderingVolumeOpenGL2)
endif()
# StreamingBenchmark: peak memory of `rbf fit --pieces K` (child processes) against K = 1;
# Docs/Fitting.md ("Pieces and streaming") has the command line and the table.
if(TARGET rbf)
  add_executable(StreamingBenchmark StreamingBenchmark.cxx)
  target_compile_definitions(StreamingBenchmark PRIVATE RBF_TOOL_PATH="$<TARGET_FILE:rbf>")
endif()
