# The Python module endocast (docs/python.md): the extension `_endocast` built from the headers
# with Debian's pybind11, placed beside the pure-Python package in the build tree so that
# PYTHONPATH=<build>/python imports it; `pip install .` builds the same through setup.py.
pybind11_add_module(_endocast NO_EXTRAS endocast_module.cpp)
target_link_libraries(_endocast PRIVATE endocast::endocast ${ENDOCAST_CODECS} Threads::Threads)
if(TARGET endocast_dev_flags)
  target_link_libraries(_endocast PRIVATE endocast_dev_flags)
endif()
if(ENDOCAST_HAVE_DICOM)
  target_link_libraries(_endocast PRIVATE endocast::dicom)
  target_compile_definitions(_endocast PRIVATE ENDOCAST_PYTHON_WITH_DICOM=1)
endif()
set_target_properties(_endocast PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/endocast)
if(ENDOCAST_HAVE_OPENMESH)
  target_link_libraries(_endocast PRIVATE endocast::openmesh)
  target_compile_definitions(_endocast PRIVATE ENDOCAST_PYTHON_WITH_OPENMESH=1)
endif()
configure_file(endocast/__init__.py ${CMAKE_CURRENT_BINARY_DIR}/endocast/__init__.py COPYONLY)
