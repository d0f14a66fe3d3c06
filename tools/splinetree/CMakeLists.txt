splinetree_tool(splinetree main.cpp)
target_compile_definitions(splinetree PRIVATE SPLINETREE_VERSION="${PROJECT_VERSION}")
