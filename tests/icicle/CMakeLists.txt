# Icicle plots and locate (issue #7).
add_executable(icicle_tests icicle_tests.cpp)
target_link_libraries(icicle_tests PRIVATE spt_icicle spt_tree spt_image GTest::gtest GTest::gtest_main)
target_compile_definitions(icicle_tests PRIVATE SKIMAGE_DATA="${SPLINETREE_SKIMAGE_DATA}")
gtest_discover_tests(icicle_tests TEST_PREFIX icicle. DISCOVERY_TIMEOUT 60)
