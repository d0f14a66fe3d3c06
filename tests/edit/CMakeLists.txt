# End-to-end tests of `splinetree edit` (Python; scikit-image and jsonschema on the independent side).
foreach(group Operations Selectors ScriptErrors SchemaAndScripts HistoryAndDeterminism Colour)
  add_test(NAME edit.${group}
           COMMAND ${CMAKE_COMMAND} -E env SPLINETREE_BIN=${CMAKE_BINARY_DIR}/bin
                   ${SPLINETREE_PYTHON} -m unittest -v test_edit.${group}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
