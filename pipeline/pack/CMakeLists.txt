# Stage 4: the archival container (drop intermediates, quantize; the writer entropy-codes).
add_library(spt_pack STATIC src/pack_stage.cpp)
target_include_directories(spt_pack PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_pack PUBLIC spt_document spt_format)

splinetree_tool(splinetree-pack src/main.cpp)
target_link_libraries(splinetree-pack PRIVATE spt_pack spt_format spt_common_headers)
