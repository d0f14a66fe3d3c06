add_executable(splinetree main.cpp)
target_compile_definitions(splinetree PRIVATE SPLINETREE_VERSION="${PROJECT_VERSION}")
install(TARGETS splinetree RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
