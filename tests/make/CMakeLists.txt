# End-to-end tests of splinetree make (Python drives the binaries in temporary folders).
set(make_groups SecondRunDoesNothing ParameterChange CorruptImage KillAndResume Shards ConcurrentDrivers
                Report Ssim Manifests Progress InputsAndIdentity)
spt_add_python_tests(make test_make ${make_groups})
foreach(group ${make_groups})
  set_tests_properties(make.${group} PROPERTIES TIMEOUT 300 LABELS make)
endforeach()
