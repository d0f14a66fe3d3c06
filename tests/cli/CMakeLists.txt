# End-to-end tests of the stage executables (Python + scikit-image as the independent side).
spt_add_python_tests(cli test_cli LosslessRoundTrip BadInput ReconstructOptions StageOptionsAndImages OutputPaths Determinism ThreadCount MemoryLimits EncodeBatch LayerSelection FrontCommand CommonCli ImageFormatLimits Orientation RealContainersMatchTheSchemas)
spt_add_python_tests(cli test_shapes SyntheticShapes DevelopmentImageQuality ColourThroughSplines)
add_test(NAME cli.InstallPrefix
         COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DIMAGE=${SPLINETREE_SKIMAGE_DATA}/camera.png
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
# Figures, not memory safety: the image quality bounds and the byte identity across thread
# counts run in the release build only (the sanitizer build runs every other test), and so does
# the memory-limit test (the sanitizers' shadow memory does not fit its limit).
set_tests_properties(cli.DevelopmentImageQuality cli.ThreadCount cli.MemoryLimits PROPERTIES LABELS no-sanitize)
