add_executable(tree_counts tree_counts.cpp)
target_link_libraries(tree_counts PRIVATE spt_tree spt_image)
add_test(NAME tree.skimage_node_counts
         COMMAND ${SPLINETREE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_skimage_counts.py
                 $<TARGET_FILE:tree_counts> ${SPLINETREE_SKIMAGE_DATA})
set_tests_properties(tree.skimage_node_counts PROPERTIES LABELS no-sanitize)  # counts: release build only

add_executable(tree_tests tree_tests.cpp)
target_link_libraries(tree_tests PRIVATE spt_tree spt_image GTest::gtest_main)
gtest_discover_tests(tree_tests TEST_PREFIX tree. DISCOVERY_TIMEOUT 60)
