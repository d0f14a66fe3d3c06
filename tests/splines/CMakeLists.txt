add_executable(test_spline_fit test_spline_fit.cpp)
target_link_libraries(test_spline_fit PRIVATE spt_splines GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_spline_fit)

# Timing study, not part of ctest: samples/s and how the cost scales with branch length.
add_executable(spline_fit_throughput spline_fit_throughput.cpp)
target_link_libraries(spline_fit_throughput PRIVATE spt_splines)
