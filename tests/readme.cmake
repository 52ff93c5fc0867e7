# The README's key reference is the key table's own output.
add_test(NAME test_readme_keys
  COMMAND ${CMAKE_COMMAND} -DCRATER=$<TARGET_FILE:crater> -DREADME=${CMAKE_SOURCE_DIR}/README.md
          -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/readme_keys.cmake)
