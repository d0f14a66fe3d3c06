add_executable(skeleton_tests skeleton_tests.cpp)
target_link_libraries(skeleton_tests PRIVATE spt_skeleton GTest::gtest GTest::gtest_main)
gtest_discover_tests(skeleton_tests)

# Not a ctest: prints throughput figures.
add_executable(skeleton_throughput skeleton_throughput.cpp)
target_link_libraries(skeleton_throughput PRIVATE spt_skeleton spt_common_headers)

# Not a ctest: skeleton statistics and throughput on the real node shapes of an image.
add_executable(skeleton_nodes skeleton_nodes.cpp)
target_link_libraries(skeleton_nodes PRIVATE spt_skeleton spt_encode spt_render spt_tree)
