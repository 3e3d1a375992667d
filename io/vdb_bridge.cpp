// OpenVDB bridge, writing: label volumes as Int32Grids "labels"/"regions" with metadata (whole, or
// by a streaming slice writer) and float/vec3 field grids, behind the C headers vp_vdb.h and
// vp_fields_io.h (reading: vdb_labels_read_bridge.cpp).
// No C++ type crosses this file's boundary; every exception becomes a vp_status + message.
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Dense.h>
#include <openvdb/tools/Prune.h>

#include <cerrno>
#include <cmath>
#include <algorithm>
#include <cstring>
#include <exception>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "vdb_common.hpp"

extern "C" {
#include "vp_atomic.h"
#include "vp_fields_io.h"
#include "vp_labels_meta.h"
#include "vp_log.h"
#include "vp_memory.h"
#include "vp_vdb.h"
}

namespace {

const int k_format_version = 1;

openvdb::math::Transform::Ptr grid_transform(const vp_grid *g)
{
    openvdb::Vec3d scale(g->spacing_mm[0], g->spacing_mm[1], g->spacing_mm[2]);
    openvdb::Vec3d trans(g->origin_mm[0], g->origin_mm[1], g->origin_mm[2]);
    openvdb::math::MapBase::Ptr map(new openvdb::math::ScaleTranslateMap(scale, trans));
    return openvdb::math::Transform::Ptr(new openvdb::math::Transform(map));
}

uint32_t file_compression()
{
    return openvdb::io::Archive::hasBloscCompression()
               ? (openvdb::io::COMPRESS_BLOSC | openvdb::io::COMPRESS_ACTIVE_MASK)
               : (openvdb::io::COMPRESS_ZIP | openvdb::io::COMPRESS_ACTIVE_MASK);
}

std::string take_json(char *s)
{
    std::string out = s ? s : "[]";
    free(s);
    return out;
}

// Writes grids into a temporary file and renames it onto path.
vp_status write_file(const char *path, const openvdb::GridPtrVec &grids)
{
    vp_atomic a;
    vp_status s = vp_atomic_begin(&a, path);
    if (s) return s;
    try {
        openvdb::io::File file(a.tmp);
        file.setCompression(file_compression());
        openvdb::MetaMap meta;
        meta.insertMeta("creator", openvdb::StringMetadata("voxphantom"));
        meta.insertMeta("vp_format_version", openvdb::Int32Metadata(k_format_version));
        file.write(grids, meta);
        file.close();
    } catch (const std::exception &e) {
        vp_atomic_abort(&a);
        return vp_error_set(VP_ERR_IO, "%s: OpenVDB write failed: %s", path, e.what());
    } catch (...) {
        vp_atomic_abort(&a);
        return vp_error_set(VP_ERR_IO, "%s: OpenVDB write failed: unknown C++ exception", path);
    }
    return vp_atomic_commit(&a);
}

// A sub-voxel geometry field as a FloatGrid "ls:NAME": allocated blocks become active leaves,
// constant blocks inactive leaf-sized tiles, and the field's `outside` the background.
openvdb::FloatGrid::Ptr field_grid(const vp_geom_field &f, const vp_grid *g)
{
    const vp_levelset &ls = f.ls;
    openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(ls.outside);
    grid->setName(std::string("ls:") + f.name);
    grid->setTransform(grid_transform(g));
    grid->setGridClass(openvdb::GRID_LEVEL_SET);
    // half precision in the file: 11 bits of mantissa place an interface within 0.002 mm at
    // 2 mm from a level, far below any voxel size, at half the file size
    grid->setSaveFloatAsHalf(true);
    openvdb::FloatTree &tree = grid->tree();
    for (int tk = 0; tk < ls.bn[2]; tk++)
        for (int tj = 0; tj < ls.bn[1]; tj++)
            for (int ti = 0; ti < ls.bn[0]; ti++) {
                size_t t = (size_t)ti + (size_t)ls.bn[0] * ((size_t)tj + (size_t)ls.bn[1] * (size_t)tk);
                openvdb::Coord o((ls.blo[0] + ti) * VP_LS_DIM, (ls.blo[1] + tj) * VP_LS_DIM, (ls.blo[2] + tk) * VP_LS_DIM);
                if (ls.idx[t] < 0) {
                    if (ls.cval[t] != ls.outside) tree.addTile(1, o, ls.cval[t], false);
                    continue;
                }
                const float *b = ls.val + (size_t)ls.idx[t] * VP_LS_VOXELS;
                openvdb::FloatTree::LeafNodeType *leaf = tree.touchLeaf(o);
                for (int k = 0; k < VP_LS_DIM; k++)
                    for (int j = 0; j < VP_LS_DIM; j++)
                        for (int i = 0; i < VP_LS_DIM; i++)
                            leaf->setValueOn(openvdb::Coord(i, j, k), b[i + VP_LS_DIM * (j + VP_LS_DIM * k)]);
            }
    return grid;
}

} // namespace

struct vp_vdb_writer {
    std::string path;
    vp_grid grid;
    openvdb::Int32Grid::Ptr labels, regions;
    std::vector<unsigned char> known; // 65536 flags: id allowed by the tissue table
    std::vector<unsigned char> done;  // per z slice
    bool check_ids = false;
    vp_tissue_table tissues;
    // Slices wait in slabs as deep as an OpenVDB leaf (8) and go into the grid together, so each
    // leaf is built once; in-order streaming holds one slab.
    struct slab {
        std::vector<uint16_t> lab, reg;
        int count = 0;
    };
    std::map<int, slab> pending;
};

static const int k_slab = 8;

extern "C" vp_status vp_vdb_writer_open(vp_vdb_writer **out, const char *path, const vp_grid *grid,
                                        const vp_tissue_table *tissues)
{
    *out = nullptr;
    if (!vp_grid_valid(grid)) return vp_error_set(VP_ERR_ARG, "%s: invalid grid", path);
    vp_vdb_writer *w = nullptr;
    try {
        vp_vdb::init();
        w = new vp_vdb_writer;
        w->path = path;
        w->grid = *grid;
        w->labels = openvdb::Int32Grid::create(0);
        w->labels->setName("labels");
        w->labels->setTransform(grid_transform(grid));
        w->done.assign((size_t)grid->nz, 0);
        vp_tissue_table_init(&w->tissues);
        if (tissues) {
            w->check_ids = true;
            w->known.assign(65536, 0);
            w->known[0] = 1; // outside
            for (int i = 0; i < tissues->n; i++) w->known[tissues->rows[i].id] = 1;
            if (vp_tissue_table_copy(&w->tissues, tissues)) {
                delete w;
                return vp_error_set(VP_ERR_MEM, "%s: out of memory", path);
            }
        }
    } catch (const std::exception &e) {
        delete w;
        return vp_error_set(VP_ERR_MEM, "%s: %s", path, e.what());
    } catch (...) {
        delete w;
        return vp_error_set(VP_ERR_MEM, "%s: unknown C++ exception", path);
    }
    *out = w;
    return VP_OK;
}

extern "C" vp_status vp_vdb_writer_slice(vp_vdb_writer *w, int k, const uint16_t *labels, const uint16_t *regions)
{
    const vp_grid &g = w->grid;
    if (k < 0 || k >= g.nz) return vp_error_set(VP_ERR_ARG, "%s: slice %d outside 0..%d", w->path.c_str(), k, g.nz - 1);
    if (w->done[(size_t)k]) return vp_error_set(VP_ERR_ARG, "%s: slice %d written twice", w->path.c_str(), k);
    try {
        if (regions && !w->regions) {
            w->regions = openvdb::Int32Grid::create(0);
            w->regions->setName("regions");
            w->regions->setTransform(grid_transform(&g));
        }
        if (w->check_ids)
            for (int j = 0; j < g.ny; j++)
                for (int i = 0; i < g.nx; i++) {
                    uint16_t id = labels[(size_t)i + (size_t)g.nx * (size_t)j];
                    if (!w->known[id])
                        return vp_error_set(VP_ERR_FORMAT, "%s: label %u at voxel (%d,%d,%d) is not in the tissue table",
                                            w->path.c_str(), (unsigned)id, i, j, k);
                }
        const size_t plane = (size_t)g.nx * (size_t)g.ny;
        const int si = k / k_slab, z0 = si * k_slab, depth = std::min(k_slab, g.nz - z0);
        vp_vdb_writer::slab &sl = w->pending[si];
        if (sl.lab.empty()) sl.lab.assign(plane * (size_t)depth, 0);
        std::copy(labels, labels + plane, sl.lab.begin() + (ptrdiff_t)(plane * (size_t)(k - z0)));
        if (regions) {
            if (sl.reg.empty()) sl.reg.assign(plane * (size_t)depth, 0);
            std::copy(regions, regions + plane, sl.reg.begin() + (ptrdiff_t)(plane * (size_t)(k - z0)));
        }
        w->done[(size_t)k] = 1;
        if (++sl.count == depth) {
            // The slab as a dense box, x fastest; copyFromDense (threaded) activates the non-zero
            // voxels and turns uniform leaves into tiles.
            openvdb::CoordBBox box(openvdb::Coord(0, 0, z0), openvdb::Coord(g.nx - 1, g.ny - 1, z0 + depth - 1));
            openvdb::tools::Dense<uint16_t, openvdb::tools::LayoutXYZ> dl(box, sl.lab.data());
            openvdb::tools::copyFromDense(dl, *w->labels, 0, false);
            if (!sl.reg.empty()) {
                openvdb::tools::Dense<uint16_t, openvdb::tools::LayoutXYZ> dr(box, sl.reg.data());
                openvdb::tools::copyFromDense(dr, *w->regions, 0, false);
            }
            w->pending.erase(si);
        }
    } catch (const std::exception &e) {
        return vp_error_set(VP_ERR_MEM, "%s: %s", w->path.c_str(), e.what());
    } catch (...) {
        return vp_error_set(VP_ERR_MEM, "%s: unknown C++ exception", w->path.c_str());
    }
    return VP_OK;
}

extern "C" void vp_vdb_writer_abort(vp_vdb_writer *w)
{
    if (!w) return;
    vp_tissue_table_free(&w->tissues);
    delete w;
}

extern "C" vp_status vp_vdb_writer_close(vp_vdb_writer *w, const vp_labels *meta)
{
    vp_status s = VP_OK;
    const vp_grid &g = w->grid;
    for (int k = 0; k < g.nz && !s; k++)
        if (!w->done[(size_t)k]) s = vp_error_set(VP_ERR_ARG, "%s: slice %d was never written", w->path.c_str(), k);
    if (s) {
        vp_vdb_writer_abort(w);
        return s;
    }
    try {
        openvdb::tools::prune(w->labels->tree());
        openvdb::Int32Grid &lg = *w->labels;
        lg.insertMeta("vp_format_version", openvdb::Int32Metadata(k_format_version));
        lg.insertMeta("dims", openvdb::Vec3IMetadata(openvdb::Vec3i(g.nx, g.ny, g.nz)));
        lg.insertMeta("spacing_mm", openvdb::Vec3DMetadata(openvdb::Vec3d(g.spacing_mm)));
        lg.insertMeta("origin_mm", openvdb::Vec3DMetadata(openvdb::Vec3d(g.origin_mm)));
        lg.insertMeta("units", openvdb::StringMetadata("mm, RAS+; index (i,j,k) = voxel centre"));
        lg.insertMeta("tissues", openvdb::StringMetadata(take_json(vp_table_to_json(&w->tissues, 1))));
        if (meta) {
            lg.insertMeta("regions_table", openvdb::StringMetadata(take_json(vp_table_to_json(&meta->regions_table, 0))));
            lg.insertMeta("landmarks", openvdb::StringMetadata(take_json(vp_landmarks_to_json(meta))));
            for (int i = 0; i < meta->n_landmarks; i++)
                lg.insertMeta(std::string("landmark:") + meta->landmarks[i].name,
                              openvdb::Vec3DMetadata(openvdb::Vec3d(meta->landmarks[i].xyz_mm)));
            if (meta->provenance) lg.insertMeta("provenance", openvdb::StringMetadata(meta->provenance));
        }
        openvdb::GridPtrVec grids;
        grids.push_back(w->labels);
        if (meta && meta->geometry) {
            char *rules = vp_geometry_rules_to_json(meta->geometry);
            if (!rules) throw std::bad_alloc();
            lg.insertMeta("geometry", openvdb::StringMetadata(take_json(rules)));
            for (int f = 0; f < meta->geometry->n_field; f++) grids.push_back(field_grid(meta->geometry->field[f], &g));
        }
        if (w->regions) {
            openvdb::tools::prune(w->regions->tree());
            if (meta)
                w->regions->insertMeta("regions_table",
                                       openvdb::StringMetadata(take_json(vp_table_to_json(&meta->regions_table, 0))));
            grids.push_back(w->regions);
        }
        s = write_file(w->path.c_str(), grids);
    } catch (const std::exception &e) {
        s = vp_error_set(VP_ERR_IO, "%s: %s", w->path.c_str(), e.what());
    } catch (...) {
        s = vp_error_set(VP_ERR_IO, "%s: unknown C++ exception", w->path.c_str());
    }
    vp_vdb_writer_abort(w);
    return s;
}

// (its steps are entry points that catch everything themselves)
extern "C" vp_status vp_vdb_write_labels(const char *path, const vp_labels *v)
{
    vp_vdb_writer *w;
    vp_status s = vp_vdb_writer_open(&w, path, &v->grid, &v->tissues);
    if (s) return s;
    size_t slice = (size_t)v->grid.nx * (size_t)v->grid.ny;
    for (int k = 0; k < v->grid.nz; k++)
        if ((s = vp_vdb_writer_slice(w, k, v->labels + slice * (size_t)k,
                                     v->regions ? v->regions + slice * (size_t)k : nullptr))) {
            vp_vdb_writer_abort(w);
            return s;
        }
    return vp_vdb_writer_close(w, v);
}

extern "C" vp_status vp_vdb_write_fields(const char *path, const vp_grid *grid, const vp_field *fields, int n)
{
    if (!vp_grid_valid(grid)) return vp_error_set(VP_ERR_ARG, "%s: invalid grid", path);
    try {
        vp_vdb::init();
        openvdb::GridPtrVec grids;
        const size_t nv = vp_grid_count(grid);
        for (int f = 0; f < n; f++) {
            const vp_field &fd = fields[f];
            if (fd.ncomp != 1 && fd.ncomp != 3)
                return vp_error_set(VP_ERR_ARG, "%s: field %s has %d components (1 or 3)", path, fd.name, fd.ncomp);
            openvdb::GridBase::Ptr out;
            if (fd.ncomp == 1) {
                openvdb::FloatGrid::Ptr gr = openvdb::FloatGrid::create(0.0f);
                openvdb::FloatGrid::Accessor acc = gr->getAccessor();
                for (size_t q = 0; q < nv; q++) {
                    float v = fd.data[q];
                    if (std::isnan(v)) continue;
                    int i = (int)(q % (size_t)grid->nx), j = (int)(q / (size_t)grid->nx % (size_t)grid->ny),
                        k = (int)(q / ((size_t)grid->nx * (size_t)grid->ny));
                    acc.setValueOn(openvdb::Coord(i, j, k), v);
                }
                out = gr;
            } else {
                openvdb::Vec3SGrid::Ptr gr = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
                gr->setVectorType(openvdb::VEC_INVARIANT);
                openvdb::Vec3SGrid::Accessor acc = gr->getAccessor();
                for (size_t q = 0; q < nv; q++) {
                    const float *p = fd.data + 3 * q;
                    if (std::isnan(p[0]) || std::isnan(p[1]) || std::isnan(p[2])) continue;
                    int i = (int)(q % (size_t)grid->nx), j = (int)(q / (size_t)grid->nx % (size_t)grid->ny),
                        k = (int)(q / ((size_t)grid->nx * (size_t)grid->ny));
                    acc.setValueOn(openvdb::Coord(i, j, k), openvdb::Vec3s(p[0], p[1], p[2]));
                }
                out = gr;
            }
            out->setName(fd.name);
            out->setTransform(grid_transform(grid));
            out->insertMeta("units", openvdb::StringMetadata(fd.units ? fd.units : ""));
            out->insertMeta("dims", openvdb::Vec3IMetadata(openvdb::Vec3i(grid->nx, grid->ny, grid->nz)));
            grids.push_back(out);
        }
        return write_file(path, grids);
    } catch (const std::exception &e) {
        return vp_error_set(VP_ERR_MEM, "%s: %s", path, e.what());
    } catch (...) {
        return vp_error_set(VP_ERR_MEM, "%s: unknown C++ exception", path);
    }
}

// Fields slab by slab: one FloatGrid or Vec3SGrid per field, NaN voxels left inactive.
struct vp_vdb_fields_writer {
    std::string path;
    vp_grid grid;
    std::vector<openvdb::GridBase::Ptr> grids;
    std::vector<int> ncomp;
};

extern "C" vp_status vp_vdb_fields_open(vp_vdb_fields_writer **out, const char *path, const vp_grid *grid,
                                        const vp_field *fields, int n)
{
    *out = nullptr;
    if (!vp_grid_valid(grid)) return vp_error_set(VP_ERR_ARG, "%s: invalid grid", path);
    vp_vdb::init();
    try {
        vp_vdb_fields_writer *w = new vp_vdb_fields_writer;
        w->path = path;
        w->grid = *grid;
        for (int f = 0; f < n; f++) {
            if (fields[f].ncomp != 1 && fields[f].ncomp != 3) {
                delete w;
                return vp_error_set(VP_ERR_ARG, "%s: field %s has %d components (1 or 3)", path, fields[f].name,
                                    fields[f].ncomp);
            }
            openvdb::GridBase::Ptr g;
            if (fields[f].ncomp == 1) g = openvdb::FloatGrid::create(0.0f);
            else {
                openvdb::Vec3SGrid::Ptr v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
                v->setVectorType(openvdb::VEC_INVARIANT);
                g = v;
            }
            g->setName(fields[f].name);
            g->setTransform(grid_transform(grid));
            g->insertMeta("units", openvdb::StringMetadata(fields[f].units ? fields[f].units : ""));
            g->insertMeta("dims", openvdb::Vec3IMetadata(openvdb::Vec3i(grid->nx, grid->ny, grid->nz)));
            w->grids.push_back(g);
            w->ncomp.push_back(fields[f].ncomp);
        }
        *out = w;
        return VP_OK;
    } catch (const std::exception &e) {
        return vp_error_set(VP_ERR_MEM, "%s: %s", path, e.what());
    }
}

extern "C" vp_status vp_vdb_fields_slab(vp_vdb_fields_writer *w, int f, int k0, int nk, const float *data)
{
    const vp_grid &g = w->grid;
    if (f < 0 || f >= (int)w->grids.size() || k0 < 0 || nk < 0 || k0 + nk > g.nz)
        return vp_error_set(VP_ERR_ARG, "%s: slab %d+%d of field %d out of range", w->path.c_str(), k0, nk, f);
    try {
        const size_t nxy = (size_t)g.nx * (size_t)g.ny;
        if (w->ncomp[f] == 1) {
            openvdb::FloatGrid::Accessor acc = openvdb::gridPtrCast<openvdb::FloatGrid>(w->grids[f])->getAccessor();
            for (int k = 0; k < nk; k++)
                for (size_t q = 0; q < nxy; q++) {
                    float v = data[(size_t)k * nxy + q];
                    if (!std::isnan(v))
                        acc.setValueOn(openvdb::Coord((int)(q % (size_t)g.nx), (int)(q / (size_t)g.nx), k0 + k), v);
                }
        } else {
            openvdb::Vec3SGrid::Accessor acc = openvdb::gridPtrCast<openvdb::Vec3SGrid>(w->grids[f])->getAccessor();
            for (int k = 0; k < nk; k++)
                for (size_t q = 0; q < nxy; q++) {
                    const float *p = data + 3 * ((size_t)k * nxy + q);
                    if (!std::isnan(p[0]) && !std::isnan(p[1]) && !std::isnan(p[2]))
                        acc.setValueOn(openvdb::Coord((int)(q % (size_t)g.nx), (int)(q / (size_t)g.nx), k0 + k),
                                       openvdb::Vec3s(p[0], p[1], p[2]));
                }
        }
    } catch (const std::exception &e) {
        return vp_error_set(VP_ERR_MEM, "%s: %s", w->path.c_str(), e.what());
    }
    return VP_OK;
}

extern "C" vp_status vp_vdb_fields_close(vp_vdb_fields_writer *w)
{
    vp_status s;
    try {
        openvdb::GridPtrVec grids(w->grids.begin(), w->grids.end());
        s = write_file(w->path.c_str(), grids);
    } catch (const std::exception &e) {
        s = vp_error_set(VP_ERR_IO, "%s: %s", w->path.c_str(), e.what());
    }
    delete w;
    return s;
}

extern "C" void vp_vdb_fields_abort(vp_vdb_fields_writer *w) { delete w; }
