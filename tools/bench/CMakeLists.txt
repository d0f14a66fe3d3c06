# Benchmarks (not tests): see the README's "Benchmarks" section for the commands.
add_executable(tree_bench tree_bench.cpp)
target_link_libraries(tree_bench PRIVATE spt_tree spt_image)
add_executable(node_iou node_iou.cpp)
target_link_libraries(node_iou PRIVATE spt_encode spt_render spt_tree)
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE spt_render spt_format)
add_executable(encode_throughput encode_throughput.cpp)
target_link_libraries(encode_throughput PRIVATE spt_encode)
