# End-to-end tests of the stage executables (Python + scikit-image as the independent side).
spt_add_python_tests(cli test_cli LosslessRoundTrip BadInput Determinism LayerSelection FrontCommand RealContainersMatchTheSchemas)
spt_add_python_tests(cli test_shapes SyntheticShapes DevelopmentImageQuality ColourThroughSplines)
