# Python package `rbfvolume`: the project's VTK modules wrapped with VTK's own wrapper, so they
# live beside `vtkmodules` of the same VTK (ParaView 5.11's VTK 9.2 or Debian's VTK 9.1) and
# mix with its classes in one pipeline. Build tree:
#   PYTHONPATH=<build>/lib/python3.X/site-packages /usr/bin/python3 -c "import rbfvolume"
# Install tree: the same path under CMAKE_INSTALL_PREFIX (see Docs/Python.md).

# The Python wrapping needs VTK's Python support and an interpreter whose minor version matches
# the one VTK was wrapped for; the Debian interpreter is the one that sees `vtkmodules`.
find_package(VTK QUIET COMPONENTS Python WrappingPythonCore)
if(NOT TARGET VTK::WrappingPythonCore OR NOT TARGET VTK::Python)
  message(WARNING "RBFVolume: this VTK has no Python wrapping support; the rbfvolume package "
    "is not built (install python3-paraview or python3-vtk9, or set RBF_WRAP_PYTHON=OFF)")
  return()
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS "/usr/bin/python3")
  set(Python3_EXECUTABLE "/usr/bin/python3" CACHE FILEPATH
    "Python interpreter the wrapped modules are built for (must see vtkmodules)")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(WARNING "RBFVolume: no Python 3 interpreter with development headers; the rbfvolume "
    "package is not built")
  return()
endif()

set(RBF_PYTHON_SITE "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
  CACHE STRING "Where the rbfvolume package goes, relative to the build and install trees")
mark_as_advanced(RBF_PYTHON_SITE)

vtk_module_wrap_python(
  MODULES ${rbf_modules}
  TARGET RBFVolume::PythonModules
  WRAPPED_MODULES _rbf_wrapped
  PYTHON_PACKAGE rbfvolume
  MODULE_DESTINATION "${RBF_PYTHON_SITE}"
  LIBRARY_DESTINATION "${CMAKE_INSTALL_LIBDIR}"
  CMAKE_DESTINATION "${RBF_INSTALL_CMAKE_DIR}"
  INSTALL_HEADERS OFF
  INSTALL_EXPORT RBFVolumePython
  BUILD_STATIC OFF)

# The package's own __init__.py re-exports every wrapped class: the generated extension module
# names (RBFVolumeFilters, RBFVolumeRendering, ...) are an implementation detail.
set(_rbf_py_modules)
foreach(_m IN LISTS _rbf_wrapped)
  get_property(_lib TARGET "${_m}" PROPERTY OUTPUT_NAME)
  if(NOT _lib)
    get_property(_lib GLOBAL PROPERTY "_vtk_module_${_m}_library_name")
  endif()
  list(APPEND _rbf_py_modules "${_lib}")
endforeach()
string(REPLACE ";" "\", \"" RBF_PYTHON_EXTENSIONS "${_rbf_py_modules}")
set(RBF_PYTHON_EXTENSIONS "\"${RBF_PYTHON_EXTENSIONS}\"")
set(_rbf_py_build_dir "${CMAKE_BINARY_DIR}/${RBF_PYTHON_SITE}/rbfvolume")

# Preload shim so VTK < 9.3's XML readers work with Debian 12's expat (see ExpatFix/); the
# package loads it itself where it can, so it needs the library's place relative to itself.
add_subdirectory(ExpatFix)
set(RBF_EXPAT_FIX_NAME "")
set(RBF_EXPAT_FIX_RELATIVE "")
set(RBF_EXPAT_FIX_BUILD "")
if(TARGET rbf_expat_reparse_fix)
  set(RBF_EXPAT_FIX_NAME "librbf_expat_reparse_fix.so")
  file(RELATIVE_PATH _rbf_fix_rel "/p/${RBF_PYTHON_SITE}/rbfvolume" "/p/${CMAKE_INSTALL_LIBDIR}")
  set(RBF_EXPAT_FIX_RELATIVE "${_rbf_fix_rel}/${RBF_EXPAT_FIX_NAME}")
  set(RBF_EXPAT_FIX_BUILD "${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/${RBF_EXPAT_FIX_NAME}")
endif()
configure_file("${CMAKE_CURRENT_SOURCE_DIR}/rbfvolume/__init__.py.in"
  "${_rbf_py_build_dir}/__init__.py" @ONLY)
install(FILES "${_rbf_py_build_dir}/__init__.py"
  DESTINATION "${RBF_PYTHON_SITE}/rbfvolume" COMPONENT python)

# Where tests and examples find the package in the build tree.
set(RBF_PYTHON_BUILD_SITE "${CMAKE_BINARY_DIR}/${RBF_PYTHON_SITE}" CACHE INTERNAL "")
set(RBF_PYTHON_EXECUTABLE "${Python3_EXECUTABLE}" CACHE INTERNAL "")

