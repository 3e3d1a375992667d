// vp_vdb_reader (io/vdb_reader.hpp): a .vdb file's grids read in the steps of
// openvdb::io::File (open: header, stream tags, file metadata, grid descriptors; readGrid: the
// descriptor's grid created, its stream seeked to it, io::Archive::readGrid), each read through
// a stream of its own over windows of the file read with pread, where a seek moves a position.
#include "vdb_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <istream>
#include <streambuf>
#include <type_traits>
#include <vector>

namespace {

// An input stream buffer over the size bytes of file fd, a window of them at a time (pread: no
// lseek, and the window is kept across seeks that land in it). Seeks past the end succeed, as
// an ifstream's do (lseek allows them), and the reads there find the end of the file. The
// resident set holds a window, not the file (a box read on a rank reads little of it).
class preadbuf : public std::streambuf {
public:
    preadbuf(int fd, int64_t size) : mFd(fd), mSize(size), mWin((size_t)kWindow) { setg(win(), win(), win()); }

protected:
    int_type underflow() override
    {
        if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
        const int64_t p = pos();
        if (!fill(p)) return traits_type::eof();
        return traits_type::to_int_type(*gptr());
    }
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override
    {
        const int64_t from = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? pos() : mSize;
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
        if (n <= 0 || n > mSize - pos()) return 0;
        std::streamsize done = 0;
        while (done < n) {
            if (gptr() == egptr()) {
                const int64_t p = pos();
                if (n - done >= kWindow) { /* a large read straight into the caller's buffer */
                    const ssize_t got = pread(mFd, s + done, (size_t)(n - done), (off_t)p);
                    if (got <= 0) return done;
                    done += got;
                    mAt = p + got;
                    setg(win(), win(), win());
                    continue;
                }
                if (!fill(p)) return done;
            }
            const std::streamsize k = std::min<std::streamsize>(n - done, egptr() - gptr());
            memcpy(s + done, gptr(), (size_t)k);
            gbump((int)k);
            done += k;
        }
        return done;
    }

private:
    static constexpr std::streamsize kWindow = 1 << 16;
    char *win() { return mWin.data(); }
    int64_t pos() const { return mAt + (gptr() - eback()); }
    // the window from p (false at the end or on an error)
    bool fill(int64_t p)
    {
        ssize_t got = p < mSize ? pread(mFd, win(), (size_t)std::min<int64_t>(kWindow, mSize - p), (off_t)p) : 0;
        mAt = p;
        setg(win(), win(), win() + (got > 0 ? got : 0));
        return got > 0;
    }
    pos_type place(int64_t p)
    {
        if (p < 0) return pos_type(off_type(-1));
        if (p >= mAt && p <= mAt + (egptr() - eback())) setg(eback(), eback() + (p - mAt), egptr());
        else mAt = p, setg(win(), win(), win());
        return pos_type((off_type)p);
    }
    int mFd;
    int64_t mSize, mAt = 0; // mAt: the file offset of the window's first byte
    std::vector<char> mWin;
};

// A stream over the file tagged as io::File tags its own (its metadata kept alive with it).
struct file_stream {
    preadbuf buf;
    std::istream is;
    openvdb::io::StreamMetadata::Ptr meta;
    file_stream(int fd, int64_t n) : buf(fd, n), is(&buf), meta(new openvdb::io::StreamMetadata)
    {
        meta->setSeekable(true);
        openvdb::io::setStreamMetadataPtr(is, meta, /*transfer=*/false);
    }
};

} // namespace

vp_vdb_reader::vp_vdb_reader(const std::string &path) : mPath(path)
{
    mFd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (mFd < 0) OPENVDB_THROW(openvdb::IoError, "could not open file " << path);
    struct stat sb;
    if (fstat(mFd, &sb) == 0 && S_ISREG(sb.st_mode)) mSize = (int64_t)sb.st_size;
    // (anything else, a directory among them, reads as no bytes: not a VDB file)
    try {
        file_stream s(mFd, mSize);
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
            if (at < 0 || (int64_t)at >= mSize)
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
        close(mFd);
        throw;
    }
}

vp_vdb_reader::~vp_vdb_reader() { close(mFd); }

void vp_vdb_reader::tag(std::istream &is) const
{
    // (these read the header's numbers only: any thread may tag its own stream)
    vp_vdb_reader *self = const_cast<vp_vdb_reader *>(this);
    self->setFormatVersion(is);
    self->setLibraryVersion(is);
    self->setDataCompression(is);
}

// io::File::findDescriptor: the first grid of that name, or of "name[N]" the N-th one's
const openvdb::io::GridDescriptor &vp_vdb_reader::find(const std::string &name) const
{
    using GD = openvdb::io::GridDescriptor;
    const std::string unique = GD::stringAsUniqueName(name);
    auto range = mGrids.equal_range(name);
    if (range.first == range.second) range = mGrids.equal_range(GD::stripSuffix(unique));
    for (auto it = range.first; it != range.second; ++it)
        if (name == unique || it->second.uniqueName() == unique || it->second.uniqueName() == name) return it->second;
    OPENVDB_THROW(openvdb::KeyError, mPath << " has no grid named \"" << name << "\"");
}

bool vp_vdb_reader::hasGrid(const std::string &name) const
{
    try {
        find(name);
        return true;
    } catch (const openvdb::KeyError &) {
        return false;
    }
}

int64_t vp_vdb_reader::gridBytes(const std::string &name) const
{
    if (!inputHasGridOffsets()) return 0;
    const openvdb::io::GridDescriptor &gd = find(name);
    return gd.getEndPos() - gd.getGridPos();
}

openvdb::GridBase::Ptr vp_vdb_reader::create(const openvdb::io::GridDescriptor &gd) const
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
template <typename Box> openvdb::GridBase::Ptr vp_vdb_reader::read(const std::string &name, const Box &box) const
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
    file_stream s(mFd, mSize);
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

openvdb::GridBase::Ptr vp_vdb_reader::readGrid(const std::string &name) const { return read(name, nullptr); }

openvdb::GridBase::Ptr vp_vdb_reader::readGrid(const std::string &name, const openvdb::BBoxd &bbox) const
{
    return read(name, bbox);
}

openvdb::GridBase::Ptr vp_vdb_reader::readGridMetadata(const std::string &name) const
{
    if (!inputHasGridOffsets()) return read(name, nullptr)->copyGridWithNewTree();
    const openvdb::io::GridDescriptor &gd = find(name);
    openvdb::GridBase::Ptr grid = create(gd);
    file_stream s(mFd, mSize);
    tag(s.is);
    gd.seekToGrid(s.is);
    // (io::File::readGridPartial without the topology)
    readGridCompression(s.is);
    grid->readMeta(s.is);
    if (openvdb::io::getFormatVersion(s.is) >= openvdb::OPENVDB_FILE_VERSION_GRID_INSTANCING) grid->readTransform(s.is);
    return grid->copyGridWithNewTree();
}
