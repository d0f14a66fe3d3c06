# The one-time encode in one process (tree -> skeletonize -> fit-splines -> pack), with presets.
add_library(spt_encode STATIC src/encode_stage.cpp)
target_include_directories(spt_encode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_encode PUBLIC spt_tree spt_skeletonize_stage spt_fit_stage spt_pack spt_image)

splinetree_tool(splinetree-encode src/main.cpp)
target_link_libraries(splinetree-encode PRIVATE spt_encode spt_format spt_common_headers)
