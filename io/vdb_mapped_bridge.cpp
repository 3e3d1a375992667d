// vp_vdb_mapped (io/vdb_mapped.hpp): a .vdb file's grids read from a read-only mapping of it,
// in the steps of openvdb::io::File (open: header, stream tags, file metadata, grid descriptors;
// readGrid: the descriptor's grid created, its stream seeked to it, io::Archive::readGrid), each
// read through a stream of its own over the mapping, where a seek moves a pointer.
#include "vdb_mapped.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <istream>
#include <streambuf>
#include <type_traits>

namespace {

// An input stream buffer over n bytes at b. Seeks past the end succeed, as an ifstream's do
// (lseek allows them), and the reads there find the end of the file.
class membuf : public std::streambuf {
public:
    membuf(const char *b, size_t n) : mSize((off_type)n)
    {
        char *p = const_cast<char *>(b);
        setg(p, p, p + n);
    }

protected:
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override
    {
        const off_type cur = mBeyond ? mSize + mBeyond : (off_type)(gptr() - eback());
        const off_type from = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? cur : mSize;
        return (which & std::ios_base::in) ? place(from + off) : pos_type(off_type(-1));
    }
    pos_type seekpos(pos_type p, std::ios_base::openmode which) override
    {
        return (which & std::ios_base::in) ? place((off_type)p) : pos_type(off_type(-1));
    }

    // A read beyond the end reads nothing: the stream fails (an ifstream copies what is left
    // into the caller's buffer, which a damaged size in the file may make too small; only sizes
    // beyond the address space failed there, in the system call)
    std::streamsize xsgetn(char *s, std::streamsize n) override
    {
        if (n <= 0 || n > egptr() - gptr()) return 0;
        memcpy(s, gptr(), (size_t)n);
        setg(eback(), gptr() + n, egptr());
        return n;
    }

private:
    pos_type place(off_type p)
    {
        if (p < 0) return pos_type(off_type(-1));
        const off_type at = p < mSize ? p : mSize;
        setg(eback(), eback() + at, eback() + mSize);
        mBeyond = p - at;
        return pos_type(p);
    }
    off_type mSize, mBeyond = 0;
};

// A stream over the mapping tagged as io::File tags its own (its metadata kept alive with it).
struct mem_stream {
    membuf buf;
    std::istream is;
    openvdb::io::StreamMetadata::Ptr meta;
    mem_stream(const char *b, size_t n) : buf(b, n), is(&buf), meta(new openvdb::io::StreamMetadata)
    {
        meta->setSeekable(true);
        openvdb::io::setStreamMetadataPtr(is, meta, /*transfer=*/false);
    }
};

} // namespace

vp_vdb_mapped::vp_vdb_mapped(const std::string &path) : mPath(path)
{
    const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) OPENVDB_THROW(openvdb::IoError, "could not open file " << path);
    struct stat sb;
    const bool regular = fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode);
    if (regular && sb.st_size > 0) {
        // the page cache's pages, mapped at once (no page of them zeroed or copied)
        void *p = mmap(nullptr, (size_t)sb.st_size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
        if (p != MAP_FAILED) mBase = (const char *)p, mSize = (size_t)sb.st_size;
    }
    close(fd);
    // (anything else, an empty file or a directory among them, reads as no bytes: not a VDB file)
    try {
        mem_stream s(mBase, mSize);
        try {
            readHeader(s.is);
        } catch (openvdb::IoError &e) {
            if (e.what() && std::string("not a VDB file") == e.what()) OPENVDB_THROW(openvdb::IoError, path << " is not a VDB file");
            throw;
        }
        tag(s.is);
        openvdb::MetaMap meta;
        meta.readMeta(s.is);
        const int32_t n = readGridCount(s.is);
        for (int32_t i = 0; i < n; i++) {
            // (a descriptor past the end would be read from no bytes: names of uninitialised sizes)
            const std::streamoff at = s.is.tellg();
            if (at < 0 || (size_t)at >= mSize)
                OPENVDB_THROW(openvdb::IoError, "the file ends before grid " << i + 1 << " of " << n);
            openvdb::io::GridDescriptor gd;
            gd.read(s.is);
            mGrids.insert(std::make_pair(gd.gridName(), gd));
            if (inputHasGridOffsets()) {
                gd.seekToEnd(s.is);
            } else { /* no offsets to seek by: the grid follows its descriptor, read now */
                openvdb::GridBase::Ptr grid = create(gd);
                Archive::readGrid(grid, gd, s.is);
                mStreamed[gd.uniqueName()] = grid;
            }
        }
        if (!inputHasGridOffsets())
            for (const auto &it : mGrids) connectInstance(it.second, mStreamed);
    } catch (...) {
        if (mBase) munmap(const_cast<char *>(mBase), mSize);
        throw;
    }
}

vp_vdb_mapped::~vp_vdb_mapped()
{
    if (mBase) munmap(const_cast<char *>(mBase), mSize);
}

void vp_vdb_mapped::tag(std::istream &is) const
{
    // (these read the header's numbers only: any thread may tag its own stream)
    vp_vdb_mapped *self = const_cast<vp_vdb_mapped *>(this);
    self->setFormatVersion(is);
    self->setLibraryVersion(is);
    self->setDataCompression(is);
}

// io::File::findDescriptor: the first grid of that name, or of "name[N]" the N-th one's
const openvdb::io::GridDescriptor &vp_vdb_mapped::find(const std::string &name) const
{
    using GD = openvdb::io::GridDescriptor;
    const std::string unique = GD::stringAsUniqueName(name);
    auto range = mGrids.equal_range(name);
    if (range.first == range.second) range = mGrids.equal_range(GD::stripSuffix(unique));
    for (auto it = range.first; it != range.second; ++it)
        if (name == unique || it->second.uniqueName() == unique || it->second.uniqueName() == name) return it->second;
    OPENVDB_THROW(openvdb::KeyError, mPath << " has no grid named \"" << name << "\"");
}

bool vp_vdb_mapped::hasGrid(const std::string &name) const
{
    try {
        find(name);
        return true;
    } catch (const openvdb::KeyError &) {
        return false;
    }
}

int64_t vp_vdb_mapped::gridBytes(const std::string &name) const
{
    if (!inputHasGridOffsets()) return 0;
    const openvdb::io::GridDescriptor &gd = find(name);
    return gd.getEndPos() - gd.getGridPos();
}

openvdb::GridBase::Ptr vp_vdb_mapped::create(const openvdb::io::GridDescriptor &gd) const
{
    if (!openvdb::GridBase::isRegistered(gd.gridType()))
        OPENVDB_THROW(openvdb::KeyError, "Cannot read grid " << openvdb::io::GridDescriptor::nameAsString(gd.uniqueName())
                                                            << " from " << mPath << ": grid type " << gd.gridType()
                                                            << " is not registered");
    openvdb::GridBase::Ptr grid = openvdb::GridBase::createGrid(gd.gridType());
    if (grid) grid->setSaveFloatAsHalf(gd.saveFloatAsHalf());
    return grid;
}

// Box: nullptr (the whole grid) or a world box (openvdb::BBoxd) to clip to.
template <typename Box> openvdb::GridBase::Ptr vp_vdb_mapped::read(const std::string &name, const Box &box) const
{
    constexpr bool clip = !std::is_same<Box, std::nullptr_t>::value;
    if (!inputHasGridOffsets()) { /* io::File::retrieveCachedGrid */
        auto it = mStreamed.find(openvdb::io::GridDescriptor::stringAsUniqueName(name));
        if (it == mStreamed.end()) it = mStreamed.find(name);
        if (it == mStreamed.end()) OPENVDB_THROW(openvdb::KeyError, mPath << " has no grid named \"" << name << "\"");
        openvdb::GridBase::Ptr grid = it->second;
        if constexpr (clip) {
            grid = grid->deepCopyGrid();
            grid->clipGrid(box);
        }
        return grid;
    }
    const openvdb::io::GridDescriptor &gd = find(name);
    openvdb::GridBase::Ptr grid = create(gd);
    mem_stream s(mBase, mSize);
    tag(s.is);
    gd.seekToGrid(s.is);
    if constexpr (clip) Archive::readGrid(grid, gd, s.is, box);
    else Archive::readGrid(grid, gd, s.is);
    if (gd.isInstance()) { /* io::File::readGridByName: the tree is the parent's */
        const std::string parent = openvdb::io::GridDescriptor::nameAsString(gd.instanceParentName());
        if (!hasGrid(parent))
            OPENVDB_THROW(openvdb::KeyError, "missing instance parent \"" << parent << "\" for grid "
                                                                         << openvdb::io::GridDescriptor::nameAsString(gd.uniqueName())
                                                                         << " in file " << mPath);
        openvdb::GridBase::Ptr p;
        if constexpr (clip) p = read(parent, box);
        else p = read(parent, nullptr);
        if (p) grid->setTree(p->baseTreePtr());
    }
    return grid;
}

openvdb::GridBase::Ptr vp_vdb_mapped::readGrid(const std::string &name) const { return read(name, nullptr); }

openvdb::GridBase::Ptr vp_vdb_mapped::readGrid(const std::string &name, const openvdb::BBoxd &bbox) const
{
    return read(name, bbox);
}

openvdb::GridBase::Ptr vp_vdb_mapped::readGridMetadata(const std::string &name) const
{
    if (!inputHasGridOffsets()) return read(name, nullptr)->copyGridWithNewTree();
    const openvdb::io::GridDescriptor &gd = find(name);
    openvdb::GridBase::Ptr grid = create(gd);
    mem_stream s(mBase, mSize);
    tag(s.is);
    gd.seekToGrid(s.is);
    // (io::File::readGridPartial without the topology)
    readGridCompression(s.is);
    grid->readMeta(s.is);
    if (openvdb::io::getFormatVersion(s.is) >= openvdb::OPENVDB_FILE_VERSION_GRID_INSTANCING) grid->readTransform(s.is);
    return grid->copyGridWithNewTree();
}
