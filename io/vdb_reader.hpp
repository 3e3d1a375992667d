// A .vdb file read through windows of pread (io/vdb_reader_bridge.cpp), for the label reader
// of io/vdb_labels_read_bridge.cpp: the grids of the file as openvdb::io::File gives them, read through a
// stream of our own whose seeks move a position in memory. io::File reads through an
// std::ifstream, whose every tellg and seekg (two per leaf node) is an lseek system call and
// every seek a new read of its buffer: the 1 mm head's read made about 360,000 lseek and 180,000
// read calls. Any number of threads may read grids of one vp_vdb_reader at once, each through a
// stream of its own (pread takes the offset: no file position is shared). C++ only between the
// bridges: no C file includes it.
#ifndef VP_VDB_READER_HPP
#define VP_VDB_READER_HPP

#include <openvdb/io/Archive.h>
#include <openvdb/io/GridDescriptor.h>
#include <openvdb/openvdb.h>

#include <map>
#include <string>

class vp_vdb_reader : public openvdb::io::Archive {
public:
    // Opens path and reads its header and grid descriptors; throws openvdb::IoError (the
    // messages of io::File::open) where that fails.
    explicit vp_vdb_reader(const std::string &path);
    ~vp_vdb_reader() override;
    vp_vdb_reader(const vp_vdb_reader &) = delete;
    vp_vdb_reader &operator=(const vp_vdb_reader &) = delete;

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
    int mFd = -1;
    int64_t mSize = 0; // bytes (0: not a regular file, or empty)
    descriptors mGrids;
    Archive::NamedGridMap mStreamed; // a file without grid offsets: every grid, read at the start
};

#endif
