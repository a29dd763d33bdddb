# Docs tests (label "docs"): the commands of README.md and Docs/*.md run as written against
# this build (docs.Commands; blocks that need ../shared/data, a GPU or a long benchmark are
# marked skip in the markdown and reported as skipped), and the pages hold no development
# history or removed switches (docs.Reference). Run under xvfb-run like the render tests.
# Conventions: Docs/DEVELOPING.md, "Docs that run".
set(_py "${RBF_PYTHON_EXECUTABLE}")
if(NOT _py)
  set(_py "/usr/bin/python3")
endif()
set(_script "${CMAKE_CURRENT_SOURCE_DIR}/doctest.py")

add_test(NAME docs.Reference
  COMMAND "${_py}" "${_script}" reference --source "${PROJECT_SOURCE_DIR}")
set_tests_properties(docs.Reference PROPERTIES LABELS "docs" TIMEOUT 60)

if(TARGET rbf)
  add_test(NAME docs.Commands
    COMMAND "${_py}" "${_script}" commands --source "${PROJECT_SOURCE_DIR}"
      --build "${CMAKE_BINARY_DIR}" --work "${CMAKE_CURRENT_BINARY_DIR}/work"
      --python "${_py}" --preload "${RBF_EXPAT_FIX}")
  set_tests_properties(docs.Commands PROPERTIES LABELS "docs" TIMEOUT 2400
    RUN_SERIAL TRUE)
endif()
