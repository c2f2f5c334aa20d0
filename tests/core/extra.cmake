# Compile-time schema checks: a typo in a node type or relation fails to compile with a readable message.
dyngraph_expect_compile_errors(core_schema_typos_fail_to_compile
  ${CMAKE_CURRENT_SOURCE_DIR}/core/compile_fail/schema_typos.cpp
  "WRONG_NODE_TYPE|this node type is not part of the graph's schema"
  "WRONG_RELATION|this relation is not part of the graph's schema")
