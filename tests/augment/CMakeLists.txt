add_executable(augment_tests augment_tests.cpp)
target_link_libraries(augment_tests PRIVATE spt_augment GTest::gtest GTest::gtest_main)
gtest_discover_tests(augment_tests DISCOVERY_TIMEOUT 60)

# End to end on four real MNIST digits (tests/augment/data, no network): variants differ from
# the original, keep its shape (IoU bound), are byte-identical for a seed and any -j, exactly N
# files; bad inputs fail with one line and write nothing.
spt_add_python_tests(augment test_augment Variants BadInput)
