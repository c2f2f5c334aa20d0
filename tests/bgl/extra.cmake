# A RelationView needs a relation from a node type to itself; anything else is a readable compile error.
dyngraph_expect_compile_errors(bgl_relation_view_types_fail_to_compile
  ${CMAKE_CURRENT_SOURCE_DIR}/bgl/compile_fail/relation_view_types.cpp
  "MIXED_TYPES|the relation must join a node type to itself")
