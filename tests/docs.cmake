# The key reference in docs/scene-keys.md is the key table's own output, byte for byte.
add_test(NAME test_doc_keys
  COMMAND ${CMAKE_COMMAND} -DCRATER=$<TARGET_FILE:crater> -DDOC=${CMAKE_SOURCE_DIR}/docs/scene-keys.md
          -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/doc_keys.cmake)
