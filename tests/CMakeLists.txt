find_package(GTest REQUIRED)
include(GoogleTest)
set(SPLINETREE_PYTHON /usr/bin/python3)
set(SPLINETREE_SKIMAGE_DATA /usr/lib/python3/dist-packages/skimage/data)

# Registers `python3 -m unittest -v MODULE.GROUP` as the ctest PREFIX.GROUP for every group given,
# run in the calling folder with SPLINETREE_BIN pointing at the built tools.
function(spt_add_python_tests prefix module)
  foreach(group ${ARGN})
    add_test(NAME ${prefix}.${group}
             COMMAND ${CMAKE_COMMAND} -E env SPLINETREE_BIN=${CMAKE_BINARY_DIR}/bin
                     ${SPLINETREE_PYTHON} -m unittest -v ${module}.${group}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  endforeach()
endfunction()
foreach(area format tree skeleton splines render cli encode edit icicle augment make)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
