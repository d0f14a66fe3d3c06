add_executable(render_tests render_tests.cpp shape_cache_tests.cpp)
target_link_libraries(render_tests PRIVATE spt_render spt_render_image GTest::gtest GTest::gtest_main)
target_include_directories(render_tests PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/reconstruct/src)
gtest_discover_tests(render_tests TEST_PREFIX render. DISCOVERY_TIMEOUT 60)

# Benchmark, not a ctest: render_throughput [nodes] [threads] [reps]
add_executable(render_throughput render_throughput.cpp)
target_link_libraries(render_throughput PRIVATE spt_render)

# Benchmark, not a ctest: render_cpu IN.spt [reps] [threads] (full render of a container, one thread by default)
add_executable(render_cpu render_cpu.cpp)
target_link_libraries(render_cpu PRIVATE spt_render spt_format)
