# The VTK-free CUDA benchmark and its raw-texture anchor, defined once for both builds (with
# VTK: Benchmarks/CMakeLists.txt; without: the top-level file, for the GPU pack).
add_executable(CudaBenchmark "${CMAKE_CURRENT_LIST_DIR}/CudaBenchmark.cxx"
  "${CMAKE_CURRENT_LIST_DIR}/RawTextureCaster.cu")
target_link_libraries(CudaBenchmark PRIVATE rbfcore)
target_compile_definitions(CudaBenchmark PRIVATE RBF_BENCH_HAVE_ANCHOR=1)
target_compile_options(CudaBenchmark PRIVATE
  $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -diag-suppress=20012 -lineinfo>)
