# Per-node skeleton library (the stage executable is built elsewhere on top of it).
add_library(spt_skeleton STATIC src/skeleton.cpp)
target_include_directories(spt_skeleton PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_skeleton PUBLIC spt_document)

# Stage 2: every node's CC -> skeleton branches (SKEL).
add_library(spt_skeletonize_stage STATIC src/skeletonize_stage.cpp)
target_include_directories(spt_skeletonize_stage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_skeletonize_stage PUBLIC spt_skeleton spt_tree spt_common_headers)
splinetree_tool(splinetree-skeletonize src/main.cpp)
target_link_libraries(splinetree-skeletonize PRIVATE spt_skeletonize_stage spt_format spt_common_headers)
