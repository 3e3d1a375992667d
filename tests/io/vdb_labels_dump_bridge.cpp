// An independent reader for the tests: opens a .vdb with the OpenVDB library alone (no voxphantom
// code) and writes the Int32Grid "labels" (and "regions" when present) as dense little-endian
// int32 arrays over the index box [0, dims) of the grid's "dims" metadata, else its active
// bounding box, x fastest, with the box and the grid's index-to-world map as JSON text:
//   vdb_labels_dump IN.vdb OUT_PREFIX  ->  OUT_PREFIX.json, OUT_PREFIX.labels.i32 [, .regions.i32]
// tests/io/test_io_vdb_oracle.py compares every voxel with what nibabel reads from a NIfTI.
#include <openvdb/openvdb.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

static bool dump(openvdb::Int32Grid::Ptr grid, const openvdb::CoordBBox &box, const std::string &path)
{
    std::vector<int32_t> out;
    const openvdb::Coord d = box.dim();
    out.reserve(size_t(d.x()) * d.y() * d.z());
    auto acc = grid->getConstAccessor();
    for (int k = box.min().z(); k <= box.max().z(); k++)
        for (int j = box.min().y(); j <= box.max().y(); j++)
            for (int i = box.min().x(); i <= box.max().x(); i++) out.push_back(acc.getValue(openvdb::Coord(i, j, k)));
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char *>(out.data()), std::streamsize(out.size() * sizeof(int32_t)));
    return bool(f);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        std::fprintf(stderr, "usage: vdb_labels_dump IN.vdb OUT_PREFIX\n");
        return 2;
    }
    openvdb::initialize();
    try {
        openvdb::io::File file(argv[1]);
        file.open();
        auto labels = openvdb::gridPtrCast<openvdb::Int32Grid>(file.readGrid("labels"));
        openvdb::Int32Grid::Ptr regions;
        if (file.hasGrid("regions")) regions = openvdb::gridPtrCast<openvdb::Int32Grid>(file.readGrid("regions"));
        file.close();
        if (!labels) {
            std::fprintf(stderr, "%s: grid \"labels\" is not an Int32Grid\n", argv[1]);
            return 1;
        }
        openvdb::CoordBBox box;
        openvdb::Vec3i dims;
        bool has_dims = false;
        if (auto m = labels->getMetadata<openvdb::Vec3IMetadata>("dims")) {
            dims = m->value();
            box = openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(dims[0] - 1, dims[1] - 1, dims[2] - 1));
            has_dims = true;
        } else box = labels->evalActiveVoxelBoundingBox();
        const openvdb::math::Transform &xf = labels->transform();
        openvdb::Vec3d o = xf.indexToWorld(openvdb::Vec3d(0, 0, 0));
        openvdb::Vec3d ex = xf.indexToWorld(openvdb::Vec3d(1, 0, 0)) - o, ey = xf.indexToWorld(openvdb::Vec3d(0, 1, 0)) - o,
                       ez = xf.indexToWorld(openvdb::Vec3d(0, 0, 1)) - o;
        std::string prefix = argv[2];
        bool ok = dump(labels, box, prefix + ".labels.i32");
        if (regions) ok = ok && dump(regions, box, prefix + ".regions.i32");
        std::FILE *j = std::fopen((prefix + ".json").c_str(), "w");
        if (!j || !ok) {
            std::fprintf(stderr, "%s: cannot write the dump\n", prefix.c_str());
            return 1;
        }
        std::fprintf(j,
                     "{\"box_min\": [%d, %d, %d], \"box_max\": [%d, %d, %d], \"has_dims\": %s, \"regions\": %s,\n"
                     " \"index0_world\": [%.17g, %.17g, %.17g],\n"
                     " \"axes_world\": [[%.17g, %.17g, %.17g], [%.17g, %.17g, %.17g], [%.17g, %.17g, %.17g]],\n"
                     " \"active_voxels\": %llu, \"background\": %d}\n",
                     box.min().x(), box.min().y(), box.min().z(), box.max().x(), box.max().y(), box.max().z(),
                     has_dims ? "true" : "false", regions ? "true" : "false", o[0], o[1], o[2], ex[0], ex[1], ex[2],
                     ey[0], ey[1], ey[2], ez[0], ez[1], ez[2], (unsigned long long)labels->activeVoxelCount(),
                     labels->background());
        std::fclose(j);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "%s: %s\n", argv[1], e.what());
        return 1;
    }
    return 0;
}
