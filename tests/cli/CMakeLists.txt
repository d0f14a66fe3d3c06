# End-to-end tests of the stage executables (Python + scikit-image as the independent side).
foreach(group LosslessRoundTrip BadInput Determinism LayerSelection FrontCommand RealContainersMatchTheSchemas)
  add_test(NAME cli.${group}
           COMMAND ${CMAKE_COMMAND} -E env SPLINETREE_BIN=${CMAKE_BINARY_DIR}/bin
                   ${SPLINETREE_PYTHON} -m unittest -v test_cli.${group}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
foreach(group SyntheticShapes DevelopmentImageQuality ColourThroughSplines)
  add_test(NAME cli.${group}
           COMMAND ${CMAKE_COMMAND} -E env SPLINETREE_BIN=${CMAKE_BINARY_DIR}/bin
                   ${SPLINETREE_PYTHON} -m unittest -v test_shapes.${group}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
