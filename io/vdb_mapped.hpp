// A .vdb file read from memory (io/vdb_mapped_bridge.cpp), for the label reader of
// io/vdb_bridge.cpp: the grids of the file as openvdb::io::File gives them, read from one
// read-only mapping of the file through a stream over memory. io::File reads through an
// std::ifstream, whose every tellg and seekg (two per leaf node) is an lseek system call and
// every seek a new read of its buffer: the 1 mm head's read made about 360,000 lseek and 180,000
// read calls. Any number of threads may read grids of one vp_vdb_mapped at once, each through a
// stream of its own. C++ only between the bridges: no C file includes it.
#ifndef VP_VDB_MAPPED_HPP
#define VP_VDB_MAPPED_HPP

#include <openvdb/io/Archive.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/openvdb.h>

#include <map>
#include <string>

class vp_vdb_mapped : public openvdb::io::Archive {
public:
    // Maps path and reads its header and grid descriptors; throws openvdb::IoError (the messages
    // of io::File::open) where that fails.
    explicit vp_vdb_mapped(const std::string &path);
    ~vp_vdb_mapped() override;
    vp_vdb_mapped(const vp_vdb_mapped &) = delete;
    vp_vdb_mapped &operator=(const vp_vdb_mapped &) = delete;

    bool hasGrid(const std::string &name) const;
    // The grid's bytes in the file (0 for a file without grid offsets).
    int64_t gridBytes(const std::string &name) const;
    // io::File::readGrid(name) and readGrid(name, bbox): the grid, clipped to the world box.
    openvdb::GridBase::Ptr readGrid(const std::string &name) const;
    openvdb::GridBase::Ptr readGrid(const std::string &name, const openvdb::BBoxd &bbox) const;
    // io::File::readGridMetadata: the grid's metadata and transform, its tree empty.
    openvdb::GridBase::Ptr readGridMetadata(const std::string &name) const;

private:
    using descriptors = std::multimap<std::string, openvdb::io::GridDescriptor>;
    const openvdb::io::GridDescriptor &find(const std::string &name) const;
    openvdb::GridBase::Ptr create(const openvdb::io::GridDescriptor &gd) const;
    template <typename Box> openvdb::GridBase::Ptr read(const std::string &name, const Box &box) const;
    // tags is as io::File::open tags its stream (version numbers, compression, seekable)
    void tag(std::istream &is) const;

    std::string mPath;
    const char *mBase = nullptr;
    size_t mSize = 0;
    descriptors mGrids;
    Archive::NamedGridMap mStreamed; // a file without grid offsets: every grid, read at the start
};

#endif
