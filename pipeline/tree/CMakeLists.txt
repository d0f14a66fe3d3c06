# Stage 1: image -> component tree per channel (max/min-tree, attributes, simplification).
add_library(spt_tree STATIC src/component_tree.cpp src/tree_stage.cpp src/cc_mask.cpp)
target_include_directories(spt_tree PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_tree PUBLIC spt_document spt_image spt_common_headers)


splinetree_tool(splinetree-tree src/main.cpp)
target_link_libraries(splinetree-tree PRIVATE spt_tree spt_format spt_image spt_common_headers)

