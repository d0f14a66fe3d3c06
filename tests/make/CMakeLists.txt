# End-to-end tests of splinetree make (Python drives the binaries in temporary folders).
set(make_groups SecondRunDoesNothing ParameterChange CorruptImage KillAndResume Shards ConcurrentDrivers
                Report Ssim Manifests Progress)
foreach(group ${make_groups})
  add_test(NAME make.${group}
           COMMAND ${CMAKE_COMMAND} -E env SPLINETREE_BIN=${CMAKE_BINARY_DIR}/bin
                   ${SPLINETREE_PYTHON} -m unittest -v test_make.${group}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(make.${group} PROPERTIES TIMEOUT 300 LABELS make)
endforeach()
