/* Union-find (disjoint sets) on an array of parent indices p, for connected components: every
 * element starts as its own root (p[i] = i, set by the caller); vp_uf_union(p, a, b) joins the sets
 * of a and b, the smaller root becoming the root of both, so a component's root is its smallest
 * element, whatever order the unions come in; vp_uf_find(p, x) is x's root, with path halving
 * (Tarjan & van Leeuwen 1984). One body for the index types the callers keep (int32_t, uint32_t,
 * int64_t), chosen by the type of p; static inline for the voxel and span loops that call it
 * billions of times. Not thread-safe: one thread per array. */
#ifndef VP_UNION_FIND_H
#define VP_UNION_FIND_H

#include <stdint.h>

#define VP_UF_DEFINE(T, SUFFIX)                                                  \
    static inline T vp_uf_find_##SUFFIX(T *p, T x)                               \
    {                                                                            \
        while (p[x] != x) x = p[x] = p[p[x]];                                    \
        return x;                                                                \
    }                                                                            \
    static inline void vp_uf_union_##SUFFIX(T *p, T a, T b)                      \
    {                                                                            \
        a = vp_uf_find_##SUFFIX(p, a), b = vp_uf_find_##SUFFIX(p, b);            \
        if (a < b) p[b] = a;                                                     \
        else if (b < a) p[a] = b;                                                \
    }

VP_UF_DEFINE(int32_t, i32)
VP_UF_DEFINE(uint32_t, u32)
VP_UF_DEFINE(int64_t, i64)
#undef VP_UF_DEFINE

#define vp_uf_find(p, x) \
    _Generic((p), int32_t *: vp_uf_find_i32, uint32_t *: vp_uf_find_u32, int64_t *: vp_uf_find_i64)(p, x)
#define vp_uf_union(p, a, b) \
    _Generic((p), int32_t *: vp_uf_union_i32, uint32_t *: vp_uf_union_u32, int64_t *: vp_uf_union_i64)(p, a, b)

#endif
