// OpenVDB bridge, reading: a label volume (Int32Grids "labels"/"regions" with their metadata) and
// the sub-voxel geometry stored beside it (FloatGrids "ls:NAME"), behind vp_vdb.h. No C++ type
// crosses this file's boundary; every exception becomes a vp_status + message.
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tools/Dense.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cerrno>
#include <cmath>
#include <algorithm>
#include <atomic>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "vdb_common.hpp"
#include "vdb_reader.hpp"

extern "C" {
#include "vp_labels_meta.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_vdb.h"
}

namespace {

using vp_vdb::get_meta;

// Field ls's blocks and constants from its grid (tiles: its iterator over the tiles only).
vp_status field_fill(const openvdb::FloatGrid &grid, const char *path, vp_levelset *ls, const int boff[3],
                     const openvdb::FloatTree::ValueAllCIter &tiles)
{
    if (ls->bn[0] * ls->bn[1] * ls->bn[2] == 0) return VP_OK;
    const openvdb::FloatTree &tree = grid.tree();
    // every leaf's block in one array made once (at most one block per leaf)
    vp_status s = vp_levelset_reserve(ls, tree.leafCount());
    if (s) return vp_error_set(s, "%s: %s", path, vp_error_message());
    for (auto it = tiles; it; ++it) {
        if (it.isVoxelValue()) continue;
        // the tile's blocks inside the field's box (an upper-level tile spans 4096^3 voxels)
        openvdb::CoordBBox tb = it.getBoundingBox();
        int b0[3], b1[3];
        for (int a = 0; a < 3; a++) {
            b0[a] = std::max((tb.min()[a] >> 3) - boff[a], ls->blo[a]);
            b1[a] = std::min((tb.max()[a] >> 3) - boff[a], ls->blo[a] + ls->bn[a] - 1);
        }
        for (int bk = b0[2]; bk <= b1[2]; bk++)
            for (int bj = b0[1]; bj <= b1[1]; bj++)
                for (int bi = b0[0]; bi <= b1[0]; bi++) vp_levelset_set_const(ls, bi, bj, bk, *it);
    }
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
        openvdb::Coord o = leaf->origin();
        float *b = vp_levelset_alloc_block(ls, (o[0] >> 3) - boff[0], (o[1] >> 3) - boff[1], (o[2] >> 3) - boff[2]);
        if (!b) continue; /* beyond the label grid (or the box): not part of the geometry */
        // a leaf stores its voxels z fastest (offset 64 i + 8 j + k), the block x fastest
        const float *src = leaf->buffer().data();
        for (int k = 0; k < VP_LS_DIM; k++)
            for (int j = 0; j < VP_LS_DIM; j++)
                for (int i = 0; i < VP_LS_DIM; i++)
                    b[i + VP_LS_DIM * (j + VP_LS_DIM * k)] = src[(i << 6) | (j << 3) | k];
    }
    return VP_OK;
}

// The inverse: field ls's box from the grid's leaves and tiles, then its blocks and constants.
// boff: the first block of the geometry's box in the file's blocks (a box read: its cell lo / 8).
// On an error, the message is this thread's (each_field).
vp_status field_from_grid(const openvdb::FloatGrid &grid, const char *path, const vp_grid *g, vp_levelset *ls,
                          const int boff[3])
{
    const openvdb::FloatTree &tree = grid.tree();
    openvdb::CoordBBox box;
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) box.expand(leaf->getNodeBoundingBox());
    // the tiles only: a value iterator that descends into the leaves visits every voxel, on or off
    openvdb::FloatTree::ValueAllCIter tiles = tree.cbeginValueAll();
    tiles.setMaxDepth(openvdb::FloatTree::ValueAllCIter::LEAF_DEPTH - 1);
    for (auto it = tiles; it; ++it)
        if (!it.isVoxelValue()) box.expand(it.getBoundingBox());
    int lo[3] = {0, 0, 0}, hi[3] = {-1, -1, -1};
    if (!box.empty())
        for (int a = 0; a < 3; a++) lo[a] = box.min()[a] - VP_LS_DIM * boff[a], hi[a] = box.max()[a] - VP_LS_DIM * boff[a];
    const int n[3] = {g->nx, g->ny, g->nz};
    vp_levelset_free(ls); /* read_geometry's empty placeholder */
    vp_status s = vp_levelset_init(ls, n, lo, hi, grid.background());
    if (s) return vp_error_set(s, "%s: %s", path, vp_error_message());
    return field_fill(grid, path, ls, boff, tiles);
}

// Runs job(f) for f = 0 .. n - 1 on TBB's threads (OpenVDB's own pool), the costliest first:
// each thread takes the next field of one queue in the order of cost (a field's bytes in the
// file), so that the large ones start at once and the small ones fill in after them (the 1 mm
// head's body field alone is two fifths of its fields' read, and in the fields' order it went to
// one thread while the other read the rest of them before fat_inner, the second largest). The
// first failure's status and message (job's thread's vp_error_message) come back on this thread.
template <typename Job> vp_status each_field(int n, const std::vector<int64_t> &cost, const Job &job)
{
    std::vector<vp_status> st((size_t)n, VP_OK);
    std::vector<std::string> msg((size_t)n);
    std::vector<int> order((size_t)n);
    for (int f = 0; f < n; f++) order[(size_t)f] = f;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cost[(size_t)a] > cost[(size_t)b]; });
    std::atomic<int> next{0};
    const int workers = std::max(1, std::min(n, tbb::this_task_arena::max_concurrency()));
    tbb::parallel_for(0, workers, [&](int) {
        for (int q; (q = next++) < n;) {
            const size_t f = (size_t)order[(size_t)q];
            if ((st[f] = job((int)f))) msg[f] = vp_error_message();
        }
    });
    for (int f = 0; f < n; f++)
        if (st[(size_t)f]) return vp_error_set(st[(size_t)f], "%s", msg[(size_t)f].c_str());
    return VP_OK;
}

// The world box (mm) of the centres of cells lo .. hi, which OpenVDB's clipped read turns back
// into those cells (rounding to the nearest cell).
openvdb::BBoxd world_box(const openvdb::math::Transform &xf, const int lo[3], const int hi[3])
{
    return openvdb::BBoxd(xf.indexToWorld(openvdb::Vec3d(lo[0], lo[1], lo[2])),
                          xf.indexToWorld(openvdb::Vec3d(hi[0], hi[1], hi[2])));
}

// The geometry stored beside the labels (metadata "geometry" and grids "ls:NAME"), or none; on
// out's grid, which starts at cell lo of the file's (a box read; lo a multiple of 8, NULL: 0).
vp_status read_geometry(const vp_vdb_reader &file, const openvdb::Int32Grid &lg, const char *path, vp_labels *out,
                        const int *lo)
{
    std::string text;
    if (!get_meta(lg, "geometry", &text)) return VP_OK;
    char names[VP_GEOM_MAX_FIELDS][VP_NAME_MAX];
    int nn = 0;
    double band = 0;
    vp_status s = vp_geometry_rules_from_json(text.c_str(), path, &band, names, &nn, nullptr);
    if (s) return s;
    vp_geometry *geo = (vp_geometry *)malloc(sizeof *geo);
    if (!geo) return vp_error_set(VP_ERR_MEM, "%s: out of memory for the geometry", path);
    int dims[3] = {out->grid.nx, out->grid.ny, out->grid.nz};
    s = vp_geometry_init(geo, dims, band);
    // a box read reads the blocks of the box only (OpenVDB's clipped read of the leaves)
    const int boff[3] = {lo ? lo[0] / VP_LS_DIM : 0, lo ? lo[1] / VP_LS_DIM : 0, lo ? lo[2] / VP_LS_DIM : 0};
    // (widened to whole blocks: a clipped read turns a tile that straddles the box into a leaf,
    // which would mark its block as allocated where the whole read has a constant)
    int hi[3] = {0, 0, 0};
    for (int a = 0; lo && a < 3; a++) hi[a] = lo[a] + (dims[a] + VP_LS_DIM - 1) / VP_LS_DIM * VP_LS_DIM - 1;
    for (int f = 0; f < nn && !s; f++)
        if (!file.hasGrid(std::string("ls:") + names[f]))
            s = vp_error_set(VP_ERR_FORMAT, "%s: the geometry names field '%s' but there is no grid \"ls:%s\"", path,
                             names[f], names[f]);
    // the fields in parallel, each read through a stream of its own (vp_vdb_reader) into
    // its place, added empty first in the fields' order, and its tree dropped before the next
    // (two trees at a time, not all): the reads and copies were most of a 1 mm head's read, on
    // one thread
    const int none[3] = {0, 0, 0}, empty[3] = {-1, -1, -1};
    for (int f = 0, x; f < nn && !s; f++)
        if ((s = vp_geometry_add_field(geo, names[f], none, empty, 0.0f, &x))) s = vp_error_set(s, "%s: %s", path, vp_error_message());
    std::vector<int64_t> bytes((size_t)nn);
    for (int f = 0; f < nn && !s; f++) bytes[(size_t)f] = file.gridBytes(std::string("ls:") + names[f]);
    if (!s)
        s = each_field(nn, bytes, [&](int f) -> vp_status {
            const std::string gname = std::string("ls:") + names[f];
            openvdb::FloatGrid::Ptr fg;
            try {
                openvdb::GridBase::Ptr gb = lo ? file.readGrid(gname, world_box(lg.transform(), lo, hi)) : file.readGrid(gname);
                fg = openvdb::gridPtrCast<openvdb::FloatGrid>(gb);
            } catch (const std::exception &e) { /* as the reads on this thread say it */
                return vp_error_set(VP_ERR_FORMAT, "%s: not a readable OpenVDB file: %s", path, e.what());
            } catch (...) {
                return vp_error_set(VP_ERR_FORMAT, "%s: not a readable OpenVDB file: unknown C++ exception", path);
            }
            if (!fg) return vp_error_set(VP_ERR_FORMAT, "%s: grid \"%s\" is not a float grid", path, gname.c_str());
            return field_from_grid(*fg, path, &out->grid, &geo->field[f].ls, boff);
        });
    if (!s) s = vp_geometry_rules_from_json(text.c_str(), path, &band, names, &nn, geo);
    if (!s && (s = vp_geometry_finish(geo, &out->tissues))) // (its message names no file)
        s = vp_error_set(s, "%s: %s", path, vp_error_message());
    if (s) {
        vp_geometry_free(geo);
        free(geo);
        return vp_error_set(s, "%s", vp_error_message());
    }
    vp_labels_set_geometry(out, geo);
    return VP_OK;
}

// Geometry of a label grid: from our metadata when present, else from its transform and the
// active bounding box. offset = index of the grid's voxel (0,0,0) in the file's index space.
vp_status label_geometry(const openvdb::Int32Grid &lg, const char *path, vp_grid *g, openvdb::Coord *offset)
{
    const openvdb::math::Transform &xf = lg.transform();
    if (!xf.isLinear()) return vp_error_set(VP_ERR_FORMAT, "%s: grid \"labels\" has a non-linear transform", path);
    openvdb::Mat4d m = xf.baseMap()->getAffineMap()->getMat4();
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            if (r != c && std::fabs(m(r, c)) > 1e-9 * std::fabs(m(c, c)))
                return vp_error_set(VP_ERR_FORMAT, "%s: grid \"labels\" is rotated; only axis-aligned grids are supported",
                                    path);
    for (int a = 0; a < 3; a++) {
        g->spacing_mm[a] = m(a, a);
        if (!(m(a, a) > 0)) return vp_error_set(VP_ERR_FORMAT, "%s: grid \"labels\" has a non-positive voxel size", path);
    }
    openvdb::Vec3i dims;
    if (get_meta(lg, "dims", &dims)) {
        *offset = openvdb::Coord(0, 0, 0);
        g->nx = dims[0], g->ny = dims[1], g->nz = dims[2];
    } else {
        openvdb::CoordBBox bb = lg.evalActiveVoxelBoundingBox();
        if (bb.empty()) bb = openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(0));
        *offset = bb.min();
        openvdb::Coord d = bb.dim();
        g->nx = d[0], g->ny = d[1], g->nz = d[2];
    }
    openvdb::Vec3d o = xf.indexToWorld(offset->asVec3d());
    for (int a = 0; a < 3; a++) g->origin_mm[a] = o[a];
    // The transform is exact already; the metadata copies are kept for readers without OpenVDB.
    openvdb::Vec3d sp, org;
    if (get_meta(lg, "spacing_mm", &sp) && get_meta(lg, "origin_mm", &org)) {
        vp_grid gm = *g;
        for (int a = 0; a < 3; a++) gm.spacing_mm[a] = sp[a], gm.origin_mm[a] = org[a];
        if (vp_grid_equal(&gm, g, 1e-6)) *g = gm;
    }
    if (!vp_grid_valid(g)) return vp_error_set(VP_ERR_FORMAT, "%s: invalid grid dimensions", path);
    return VP_OK;
}

// The values of an Int32Grid into a dense uint16 array over g (threaded), every voxel of it
// written (dst comes unset: vp_labels_alloc_unset); every active voxel must lie inside the dense
// box and hold an id in 0..65535.
vp_status densify(const openvdb::Int32Grid &src, const char *path, const char *what, const vp_grid *g,
                  const openvdb::Coord &offset, uint16_t *dst, bool box)
{
    openvdb::CoordBBox dense(offset, offset + openvdb::Coord(g->nx - 1, g->ny - 1, g->nz - 1));
    if (src.activeVoxelCount() == 0) {
        memset(dst, 0, (size_t)g->nx * g->ny * g->nz * sizeof *dst);
        return VP_OK;
    }
    openvdb::CoordBBox act = src.evalActiveVoxelBoundingBox();
    // (a box read holds the leaves that meet the box: voxels outside it are not copied)
    if (!box && !dense.isInside(act))
        return vp_error_set(VP_ERR_FORMAT, "%s: grid \"%s\" has active voxels outside its dims", path, what);
    openvdb::math::MinMax<int32_t> mm = openvdb::tools::minMax(src.tree());
    if (mm.min() < 0 || mm.max() > 65535)
        return vp_error_set(VP_ERR_FORMAT, "%s: grid \"%s\" holds values %d..%d, not ids in 0..65535", path, what,
                            mm.min(), mm.max());
    // the dense array is fresh and untouched: huge pages before the copy touches it, which writes
    // every voxel of the box (the tree's background where it has no node), in parallel
    vp_advise_huge(dst, (size_t)g->nx * g->ny * g->nz * sizeof *dst);
    openvdb::tools::Dense<uint16_t, openvdb::tools::LayoutXYZ> d(dense, dst);
    openvdb::tools::copyToDense(src, d, false);
    return VP_OK;
}

} // namespace

// vp_vdb_read_labels, or with lo (and hi) the box lo .. hi of its cells (vp_vdb_read_labels_box).
static vp_status read_labels(const char *path, const int *lo, const int *hi, vp_labels *out, int *has_table)
{
    *has_table = 0;
    const double t0 = vp_time_now();
    FILE *probe = fopen(path, "rb");
    if (!probe) return vp_error_set(VP_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    fclose(probe);
    try {
        vp_vdb::init();
        const vp_vdb_reader file(path); /* (io::File's grids, no lseek per node) */
        if (!file.hasGrid("labels")) {
            return vp_error_set(VP_ERR_FORMAT, "%s: no grid named \"labels\"", path);
        }
        // a box read reads only the leaves that meet the box (the file's dims are its metadata)
        openvdb::Vec3i fdims;
        openvdb::GridBase::Ptr meta = lo ? file.readGridMetadata("labels") : nullptr;
        const bool box = lo && get_meta(*meta, "dims", &fdims);
        if (lo && !box) {
            return vp_error_set(VP_ERR_FORMAT, "%s: grid \"labels\" has no dims metadata: it cannot be read by box", path);
        }
        openvdb::BBoxd bbox;
        if (box) {
            for (int a = 0; a < 3; a++)
                if (lo[a] < 0 || hi[a] < lo[a] || hi[a] >= fdims[a]) {
                    return vp_error_set(VP_ERR_ARG, "%s: box %d..%d along axis %d is not inside the grid's 0..%d", path,
                                        lo[a], hi[a], a, fdims[a] - 1);
                }
            bbox = world_box(meta->transform(), lo, hi);
        }
        openvdb::GridBase::Ptr base = box ? file.readGrid("labels", bbox) : file.readGrid("labels");
        openvdb::Int32Grid::Ptr lg = openvdb::gridPtrCast<openvdb::Int32Grid>(base);
        if (!lg) {
            return vp_error_set(VP_ERR_FORMAT, "%s: grid \"labels\" is %s, expected int32", path, base->valueType().c_str());
        }
        openvdb::Int32Grid::Ptr rg;
        if (file.hasGrid("regions")) {
            rg = openvdb::gridPtrCast<openvdb::Int32Grid>(box ? file.readGrid("regions", bbox) : file.readGrid("regions"));
            if (!rg) {
                return vp_error_set(VP_ERR_FORMAT, "%s: grid \"regions\" is not int32", path);
            }
        }
        const double t1 = vp_time_now();
        vp_grid g;
        openvdb::Coord offset;
        vp_status s = label_geometry(*lg, path, &g, &offset);
        if (!s && box) { /* the box's grid: its first cell is the file's lo */
            for (int a = 0; a < 3; a++) g.origin_mm[a] += lo[a] * g.spacing_mm[a];
            g.nx = hi[0] - lo[0] + 1, g.ny = hi[1] - lo[1] + 1, g.nz = hi[2] - lo[2] + 1;
            offset = openvdb::Coord(lo[0], lo[1], lo[2]);
        }
        if (!s) s = vp_labels_alloc_unset(out, &g, rg != nullptr);
        if (!s) s = densify(*lg, path, "labels", &g, offset, out->labels, box);
        if (!s && rg) s = densify(*rg, path, "regions", &g, offset, out->regions, box);
        // the trees are copied: their nodes go before the level sets are read (the grids'
        // metadata and transforms stay)
        lg->clear();
        if (rg) rg->clear();
        const double t2 = vp_time_now();
        std::string text;
        if (!s && get_meta(*lg, "tissues", &text)) {
            s = vp_table_from_json(text.c_str(), path, &out->tissues);
            *has_table = 1;
        }
        if (!s && get_meta(*lg, "regions_table", &text)) s = vp_table_from_json(text.c_str(), path, &out->regions_table);
        if (!s && get_meta(*lg, "landmarks", &text)) s = vp_landmarks_from_json(text.c_str(), path, out);
        if (!s && get_meta(*lg, "provenance", &text)) s = vp_labels_set_provenance(out, text.c_str());
        if (!s && box && (lo[0] % VP_LS_DIM || lo[1] % VP_LS_DIM || lo[2] % VP_LS_DIM) && get_meta(*lg, "geometry", &text))
            s = vp_error_set(VP_ERR_ARG, "%s: a box read of a volume with a geometry must start at a multiple of %d cells", path,
                             VP_LS_DIM);
        if (!s) s = read_geometry(file, *lg, path, out, box ? lo : nullptr);
        // where a read's time goes (docs/scaling.md measures the 1 mm head's)
        if (!s)
            vp_log_debug("%s: %dx%dx%d cells read in %.2f s: grids %.2f s, dense copy %.2f s, geometry %.2f s", path, g.nx,
                         g.ny, g.nz, vp_time_now() - t0, t1 - t0, t2 - t1, vp_time_now() - t2);
        return s;
    } catch (const std::exception &e) {
        return vp_error_set(VP_ERR_FORMAT, "%s: not a readable OpenVDB file: %s", path, e.what());
    } catch (...) {
        return vp_error_set(VP_ERR_FORMAT, "%s: not a readable OpenVDB file: unknown C++ exception", path);
    }
}

extern "C" vp_status vp_vdb_read_labels(const char *path, vp_labels *out, int *has_table)
{
    // OpenVDB's trees are hundreds of thousands of small nodes (the 1 mm head: 4 of 5 page faults
    // of its read were theirs): huge pages for them where the program tuned the heap
    vp_heap_advise_huge((size_t)1 << 30);
    return read_labels(path, nullptr, nullptr, out, has_table);
}

extern "C" vp_status vp_vdb_read_labels_box(const char *path, const int lo[3], const int hi[3], vp_labels *out,
                                            int *has_table)
{
    vp_labels_init(out);
    vp_status s = read_labels(path, lo, hi, out, has_table);
    if (s) vp_labels_free(out); /* a check after the arrays (the geometry's box) must not leave them */
    return s;
}
