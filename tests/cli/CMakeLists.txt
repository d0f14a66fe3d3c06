# End-to-end tests of the stage executables (Python + scikit-image as the independent side).
spt_add_python_tests(cli test_cli LosslessRoundTrip BadInput ReconstructOptions StageOptionsAndImages OutputPaths Determinism ThreadCount EncodeBatch LayerSelection FrontCommand CommonCli ImageFormatLimits Orientation RealContainersMatchTheSchemas)
spt_add_python_tests(cli test_shapes SyntheticShapes DevelopmentImageQuality ColourThroughSplines)
add_test(NAME cli.InstallPrefix
         COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DIMAGE=${SPLINETREE_SKIMAGE_DATA}/camera.png
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/install_check.cmake)
# Figures, not memory safety: the image quality bounds and the byte identity across thread
# counts run in the release build only (the sanitizer build runs every other test).
set_tests_properties(cli.DevelopmentImageQuality cli.ThreadCount PROPERTIES LABELS no-sanitize)
