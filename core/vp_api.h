/* VP_API marks the public API of libvoxphantom. The library is built with -fvisibility=hidden, so
 * only the functions and data declared VP_API in the installed headers (VP_PUBLIC_HEADERS in
 * CMakeLists.txt) are exported from libvoxphantom.so; every other function stays inside it. */
#ifndef VP_API_H
#define VP_API_H

#if defined(__GNUC__) || defined(__clang__)
#define VP_API __attribute__((visibility("default")))
/* For the C side of a C++ bridge that is not API: the bridges are built with default visibility
 * (OpenVDB's header templates must keep one copy per program), so their own entry points say
 * hidden here. */
#define VP_INTERNAL __attribute__((visibility("hidden")))
#else
#define VP_API
#define VP_INTERNAL
#endif

#endif
