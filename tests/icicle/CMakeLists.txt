# Icicle plots and locate (issue #7).
add_executable(icicle_tests icicle_tests.cpp)
target_link_libraries(icicle_tests PRIVATE spt_icicle spt_tree spt_image GTest::gtest GTest::gtest_main)
target_compile_definitions(icicle_tests PRIVATE SKIMAGE_DATA="${SPLINETREE_SKIMAGE_DATA}")
gtest_discover_tests(icicle_tests TEST_PREFIX icicle. DISCOVERY_TIMEOUT 60)

# End-to-end (Python + numpy/scipy/scikit-image as the independent side); needs the stage
# executables in build/bin (tree, skeletonize, fit-splines, encode, reconstruct, icicle, locate).
spt_add_python_tests(icicle test_icicle Figure2 LayoutFromSvg Locate BadInput RemovedAfterEdit EditedLevels Determinism)
