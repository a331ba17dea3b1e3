// Force-included (-include) before ITK headers when the compiler is clang (the fuzz build):
// Debian's ITK 5.2 generated itk_compiler_detection.h for GCC alone, and it stops with
// "Unsupported compiler" under clang. Read it once as GCC 12 would; its include guard then
// keeps ITK's own later #include from reading it again. Clang accepts GCC's feature set.
#pragma once
#if defined(__clang__)
#pragma push_macro("__clang__")
#pragma push_macro("__GNUC__")
#pragma push_macro("__GNUC_MINOR__")
#undef __clang__
#undef __GNUC__
#undef __GNUC_MINOR__
#define __GNUC__ 12
#define __GNUC_MINOR__ 2
#include <itk_compiler_detection.h>
#pragma pop_macro("__GNUC_MINOR__")
#pragma pop_macro("__GNUC__")
#pragma pop_macro("__clang__")
#endif
