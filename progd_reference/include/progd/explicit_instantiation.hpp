#pragma once
/// \file
/// Explicit instantiation of the ProgD model's templates for float (the model's Scalar), so that a program
/// compiles the network, its losses and its batch builder once instead of in every translation unit that uses
/// them. The same pattern as dyngraph's own lists (dyngraph/util/explicit_instantiation.hpp):
///
/// Each header with such templates ends with a list macro `PROGD_INSTANTIATIONS_<HEADER>(PREFIX, Scalar)`
/// naming its instantiations, followed by `PROGD_EXTERN_FLOAT(list)`:
/// - plain header-only use (PROGD_COMPILED not defined, the `dyngraph::progd` target): the line expands to
///   nothing and every translation unit instantiates what it uses;
/// - with PROGD_COMPILED defined (the optional `dyngraph::progd_compiled` target defines it for everything that
///   links it): `extern template` declarations, so translation units use the definitions in the
///   dyngraph_progd_compiled library, whose sources (progd_reference/compiled/) expand each list with
///   PROGD_DEFINE_FLOAT.
/// Member functions defined in a class body are inline: a compiler may still instantiate those to inline them;
/// free function templates are not instantiated in the user's file at all.

#if defined(PROGD_COMPILED)
#define PROGD_EXTERN_FLOAT(LIST) LIST(extern, float)
#else
#define PROGD_EXTERN_FLOAT(LIST)
#endif
/// The explicit instantiation definitions of one list (used by the dyngraph_progd_compiled sources only).
#define PROGD_DEFINE_FLOAT(LIST) LIST(, float)
