// The C++ allocator of the fuzz targets, as a real system behaves: a request beyond what the
// process can have throws std::bad_alloc. AddressSanitizer's own operator new ends the process with
// "allocation-size-too-big" instead, and OpenVDB 10.0's reader allocates whatever a corrupt block
// header says (io::bloscFromStream, io::zipFromStream: new char[size] read from the file),
// relying on that exception, which vdb_labels_read_bridge.cpp turns into "not a readable OpenVDB file".
// Smaller blocks still come from ASan's malloc, with its red zones and leak checks.
#include <cstdlib>
#include <new>

namespace {
// A fuzz input is at most a few hundred KB: a C++ block over 24 MB while reading one is a length
// field of a corrupt file taken at its word (OpenVDB 10.0 also copies such a string whole, which
// takes seconds under ASan). OpenImageIO's scanline reader takes 64 MB chunks, so scripts/fuzz.sh
// gives the image targets VP_FUZZ_NEW_LIMIT_MB=128. The dense label volumes are C allocations,
// capped by VP_MAX_VOXELS in fuzz_targets.c.
std::size_t limit()
{
    static std::size_t bytes;
    if (!bytes) {
        const char *e = std::getenv("VP_FUZZ_NEW_LIMIT_MB");
        long mb = e ? std::strtol(e, nullptr, 10) : 0;
        bytes = std::size_t(mb > 0 ? mb : 24) << 20;
    }
    return bytes;
}

void *take(std::size_t n)
{
    if (n > limit()) throw std::bad_alloc();
    void *p = std::malloc(n ? n : 1);
    if (!p) throw std::bad_alloc();
    return p;
}

void *take_aligned(std::size_t n, std::align_val_t a)
{
    if (n > limit()) throw std::bad_alloc();
    std::size_t al = static_cast<std::size_t>(a);
    void *p = std::aligned_alloc(al, (n + al - 1) / al * al);
    if (!p) throw std::bad_alloc();
    return p;
}
} // namespace

void *operator new(std::size_t n) { return take(n); }
void *operator new[](std::size_t n) { return take(n); }
void *operator new(std::size_t n, const std::nothrow_t &) noexcept
{
    return n > limit() ? nullptr : std::malloc(n ? n : 1);
}
void *operator new[](std::size_t n, const std::nothrow_t &) noexcept
{
    return n > limit() ? nullptr : std::malloc(n ? n : 1);
}
void *operator new(std::size_t n, std::align_val_t a) { return take_aligned(n, a); }
void *operator new[](std::size_t n, std::align_val_t a) { return take_aligned(n, a); }
void operator delete(void *p) noexcept { std::free(p); }
void operator delete[](void *p) noexcept { std::free(p); }
void operator delete(void *p, std::size_t) noexcept { std::free(p); }
void operator delete[](void *p, std::size_t) noexcept { std::free(p); }
void operator delete(void *p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void *p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void *p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void *p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void *p, const std::nothrow_t &) noexcept { std::free(p); }
void operator delete[](void *p, const std::nothrow_t &) noexcept { std::free(p); }
