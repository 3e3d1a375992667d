// For the *_bridge.cpp files only (C++, in io/ and segment/): runs the body of an extern "C" entry
// point so that no C++ exception crosses into C, where nothing can catch it and the process would
// abort. An exception becomes a status and a one-line message naming what failed (the file,
// usually): std::bad_alloc VP_ERR_MEM, any other std::exception or anything else thrown the given
// code.
//     extern "C" vp_status vp_image_read(const char *path, vp_image *img)
//     {
//         return vp_bridge_guard(path, VP_ERR_FORMAT, [&] { return read_image(path, img); });
//     }
#ifndef VP_BRIDGE_GUARD_HPP
#define VP_BRIDGE_GUARD_HPP

#include <exception>
#include <new>
#include <string>

#include "vp_error.h"

// A library's message on one line (OpenImageIO's and OpenCV's can span several).
inline std::string vp_bridge_one_line(std::string s)
{
    for (char &c : s)
        if (c == '\n' || c == '\r') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    if (s.empty()) s = "unknown error";
    return s;
}

template <class Body> vp_status vp_bridge_guard(const char *what, vp_status code, Body &&body) noexcept
{
    if (!what) what = "(null)";
    try {
        return body();
    } catch (const std::bad_alloc &) {
        return vp_error_set(VP_ERR_MEM, "%s: out of memory", what);
    } catch (const std::exception &e) {
        return vp_error_set(code, "%s: %s", what, vp_bridge_one_line(e.what()).c_str());
    } catch (...) {
        return vp_error_set(code, "%s: unknown C++ exception", what);
    }
}

#endif
