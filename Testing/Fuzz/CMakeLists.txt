# The .rbf reader's bad-input corpus: a regression test built always (any compiler, no VTK:
# also runs in the sanitizer job) and, with RBF_ENABLE_FUZZING and clang, the libFuzzer target.
set(_rbf_corpus "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
add_executable(fuzzTestFuzzCorpus TestFuzzCorpus.cxx)
target_link_libraries(fuzzTestFuzzCorpus PRIVATE rbfcore)
add_test(NAME core.FuzzCorpus COMMAND fuzzTestFuzzCorpus "${_rbf_corpus}")
set_tests_properties(core.FuzzCorpus PROPERTIES LABELS "core" TIMEOUT 1800) # ASan/UBSan in .ci/run

# Writes the hand-made part of the corpus (bad-*, good-*); run by hand after a format change.
add_executable(fuzzMakeCorpus MakeCorpus.cxx)
target_link_libraries(fuzzMakeCorpus PRIVATE rbfcore)
target_include_directories(fuzzMakeCorpus PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/../Core")

if(RBF_ENABLE_FUZZING)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RBF_ENABLE_FUZZING needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # The reader's sources are compiled into the target itself so libFuzzer's coverage
  # instrumentation and ASan see them (rbfcore is built without them).
  add_executable(fuzzReadOctree FuzzReadOctree.cxx
    "${PROJECT_SOURCE_DIR}/Core/src/FileFormat.cxx"
    "${PROJECT_SOURCE_DIR}/Core/src/FileFormatCompact.cxx"
    "${PROJECT_SOURCE_DIR}/Core/src/FileFormatGrid.cxx"
    "${PROJECT_SOURCE_DIR}/Core/src/FileWrite.cxx"
    "${PROJECT_SOURCE_DIR}/Core/src/CompactNode.cxx"
    "${PROJECT_SOURCE_DIR}/Core/src/Crc32.cxx"
    "${PROJECT_SOURCE_DIR}/Core/src/Octree.cxx")
  target_include_directories(fuzzReadOctree PRIVATE
    "${PROJECT_SOURCE_DIR}/Core/include" "${PROJECT_BINARY_DIR}/Core/include")
  target_compile_options(fuzzReadOctree PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
    -fno-sanitize-recover=undefined)
  target_link_options(fuzzReadOctree PRIVATE -fsanitize=fuzzer,address,undefined)
  # The skip-grid section's xz, and the grid's code window (SkipGrid.cxx) from the library.
  target_link_libraries(fuzzReadOctree PRIVATE LibLZMA::LibLZMA rbfcore)
endif()
