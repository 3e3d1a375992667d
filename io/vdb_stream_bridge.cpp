// OpenVDB bridge: one streamed pass over a label volume's leaves and tiles (vp_vdb_scan.h). No
// C++ type crosses this file's boundary; every exception becomes a vp_status and a message.
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <mutex>
#include <vector>

extern "C" {
#include "vp_log.h"
#include "vp_vdb_scan.h"
}

namespace {

using LeafT = openvdb::Int32Tree::LeafNodeType;

// The ids of a leaf's active cells (0 elsewhere); false when one lies outside 0..65535.
bool leaf_ids(const LeafT &leaf, uint16_t ids[512])
{
    // LeafNode's offsets are z fastest; ours x fastest
    for (openvdb::Index n = 0; n < LeafT::SIZE; n++) {
        const openvdb::Coord c = LeafT::offsetToLocalCoord(n);
        const int32_t v = leaf.valueMask().isOn(n) ? leaf.getValue(n) : 0;
        if (v < 0 || v > 65535) return false;
        ids[c[0] + 8 * (c[1] + 8 * c[2])] = (uint16_t)v;
    }
    return true;
}

// The tiles above the leaves: uniform blocks the writer pruned (vp_vdb.h). The iterator stops
// at the level above the leaves, so no leaf's values are loaded here.
vp_status visit_tiles(const openvdb::Int32Tree &tree, const int dims[3], const char *path, const vp_vdb_label_visitor *v)
{
    openvdb::Int32Tree::ValueOnCIter it = tree.cbeginValueOn();
    it.setMaxDepth(openvdb::Int32Tree::ValueOnCIter::LEAF_DEPTH - 1);
    for (; it; ++it) {
        const int32_t id = *it;
        if (id < 0 || id > 65535)
            return vp_error_set(VP_ERR_FORMAT, "%s: grid \"labels\" holds a tile of value %d, not an id in 0..65535", path, id);
        if (id == 0) continue;
        const openvdb::CoordBBox b = it.getBoundingBox();
        int lo[3], hi[3], empty = 0;
        for (int a = 0; a < 3; a++) {
            lo[a] = std::max(b.min()[a], 0), hi[a] = std::min(b.max()[a], dims[a] - 1);
            empty |= hi[a] < lo[a];
        }
        if (!empty) v->tile(v->ctx, lo, hi, (uint16_t)id);
    }
    return VP_OK;
}

// Every leaf once: its values are read from the mapped file when visited (delayed loading) and
// the leaf is freed afterwards, so that at most one leaf's values are held.
vp_status visit_leaves(openvdb::Int32Tree &tree, const char *path, const vp_vdb_label_visitor *v, size_t *n_leaves)
{
    std::vector<openvdb::Coord> origins;
    origins.reserve(tree.leafCount());
    for (openvdb::Int32Tree::LeafCIter it = tree.cbeginLeaf(); it; ++it) origins.push_back(it->origin());
    // in z-major order, as the writer wrote its slabs (the mapped file is read forward)
    std::sort(origins.begin(), origins.end(), [](const openvdb::Coord &a, const openvdb::Coord &b) {
        return a[2] != b[2] ? a[2] < b[2] : a[1] != b[1] ? a[1] < b[1] : a[0] < b[0];
    });
    uint16_t ids[512];
    for (const openvdb::Coord &o : origins) {
        LeafT *leaf = tree.stealNode<LeafT>(o, tree.background(), false);
        if (!leaf) continue;
        const bool ok = leaf_ids(*leaf, ids);
        delete leaf;
        if (!ok) return vp_error_set(VP_ERR_FORMAT, "%s: grid \"labels\" holds values outside the ids 0..65535", path);
        const int origin[3] = {o[0], o[1], o[2]};
        v->leaf(v->ctx, origin, ids);
    }
    *n_leaves = origins.size();
    return VP_OK;
}

vp_status scan(const char *path, const vp_vdb_label_visitor *v, size_t *n_leaves)
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
    openvdb::io::File file(path);
    file.open(true); // delayed loading: the leaves' values stay in the file until visited
    if (!file.hasGrid("labels")) return vp_error_set(VP_ERR_FORMAT, "%s: no grid named \"labels\"", path);
    openvdb::Int32Grid::Ptr g = openvdb::gridPtrCast<openvdb::Int32Grid>(file.readGrid("labels"));
    if (!g) return vp_error_set(VP_ERR_FORMAT, "%s: grid \"labels\" is not int32", path);
    openvdb::Vec3IMetadata::ConstPtr dm = g->getMetadata<openvdb::Vec3IMetadata>("dims");
    if (!dm) return vp_error_set(VP_ERR_FORMAT, "%s: grid \"labels\" has no dims metadata: it cannot be scanned", path);
    const int dims[3] = {dm->value()[0], dm->value()[1], dm->value()[2]};
    vp_status s = v->begin(v->ctx, dims);
    if (!s) s = visit_tiles(g->tree(), dims, path, v);
    if (!s) s = visit_leaves(g->tree(), path, v, n_leaves);
    file.close();
    return s;
}

} // namespace

extern "C" vp_status vp_vdb_scan_labels(const char *path, const vp_vdb_label_visitor *v, size_t *n_leaves)
{
    size_t dummy;
    if (!n_leaves) n_leaves = &dummy;
    *n_leaves = 0;
    FILE *probe = fopen(path, "rb");
    if (!probe) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    fclose(probe);
    try {
        return scan(path, v, n_leaves);
    } catch (const std::exception &e) {
        return vp_error_set(VP_ERR_FORMAT, "%s: not a readable OpenVDB file: %s", path, e.what());
    } catch (...) {
        return vp_error_set(VP_ERR_FORMAT, "%s: not a readable OpenVDB file: unknown C++ exception", path);
    }
}
