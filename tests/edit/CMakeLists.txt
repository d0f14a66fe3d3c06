# End-to-end tests of `splinetree edit` (Python; scikit-image and jsonschema on the independent side).
spt_add_python_tests(edit test_edit Operations Selectors ScriptErrors SchemaAndScripts HistoryAndDeterminism OutputFiles Colour Batch)
