#pragma once
/// \file
/// Explicit instantiation of dyngraph's Scalar templates (tape, operations, layers, optimizers, ...) for float
/// and double, so that a program compiles them once instead of in every translation unit.
///
/// Each header with such templates ends with a list macro `DYNGRAPH_INSTANTIATIONS_<MODULE>_<HEADER>(PREFIX,
/// Scalar)` naming its instantiations, followed by `DYNGRAPH_EXTERN_FLOAT_DOUBLE(list)`:
/// - plain header-only use (DYNGRAPH_COMPILED not defined): the line expands to nothing and every translation
///   unit instantiates what it uses, as with any header-only library;
/// - with DYNGRAPH_COMPILED defined (the `dyngraph::compiled` CMake target defines it for everything that links
///   it): `extern template` declarations, so translation units use the definitions in the dyngraph_compiled
///   library, whose sources expand each list with DYNGRAPH_DEFINE_FLOAT_DOUBLE.
/// Templates on a user type (a schema, a functor) stay header-only either way.
/// Member functions defined in a class body are inline: a compiler may still instantiate those to inline them.

#if defined(DYNGRAPH_COMPILED)
#define DYNGRAPH_EXTERN_FLOAT_DOUBLE(LIST) LIST(extern, float) LIST(extern, double)
#else
#define DYNGRAPH_EXTERN_FLOAT_DOUBLE(LIST)
#endif
/// The explicit instantiation definitions of one list (used by the dyngraph_compiled sources only).
#define DYNGRAPH_DEFINE_FLOAT_DOUBLE(LIST) LIST(, float) LIST(, double)
