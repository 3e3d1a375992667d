// Shared by the OpenVDB bridges (io/vdb_bridge.cpp, io/vdb_labels_read_bridge.cpp): OpenVDB's
// one-time initialisation and typed metadata look-up. C++ only between the bridges: no C file
// includes it.
#ifndef VP_VDB_COMMON_HPP
#define VP_VDB_COMMON_HPP

#include <openvdb/openvdb.h>

#include <mutex>

namespace vp_vdb {

inline void init()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

// The grid's metadata item name as a T, when it has one of that type.
template <typename T> bool get_meta(const openvdb::GridBase &g, const char *name, T *out)
{
    auto m = g[name];
    if (!m) return false;
    try {
        *out = g.metaValue<T>(name);
        return true;
    } catch (...) {
        return false;
    }
}

} // namespace vp_vdb
#endif
