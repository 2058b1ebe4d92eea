// The counting hook behind rt/alloc_guard.h. Linked as an object library
// (incline_rt_alloc_hook) so that its definitions always enter the executable.
//
// Normal builds: the replaceable global operator new/delete family (C++17 set, aligned and
// nothrow forms included), forwarding to malloc/free. Sanitizer builds: ASan and TSan define
// operator new themselves (defining it again fails to link under TSan and would hide
// new/delete mismatches under ASan), so there the sanitizer allocator's hooks count instead.

#include <cstddef>
#include <cstdlib>
#include <new>

#include "rt/alloc_guard.h"
#include "rt/sanitizer.h"

extern "C" bool incline_rt_alloc_hook_linked() noexcept;

#if defined(INCLINE_RT_SANITIZER)

// From <sanitizer/allocator_interface.h>, declared here because g++ does not ship the header.
extern "C" int __sanitizer_install_malloc_and_free_hooks(  // NOLINT(bugprone-reserved-identifier)
    void (*malloc_hook)(const volatile void*, std::size_t),
    void (*free_hook)(const volatile void*));

namespace {
void on_malloc(const volatile void* /*ptr*/, std::size_t /*size*/) {
  incline::rt::AllocCounter::note_allocation();
}
void on_free(const volatile void* /*ptr*/) {
  incline::rt::AllocCounter::note_free();
}
const bool g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free) != 0;
}  // namespace

extern "C" bool incline_rt_alloc_hook_linked() noexcept {
  return g_hooks_installed;
}

#else  // replace operator new/delete

namespace {

void* allocate(std::size_t size) {
  incline::rt::AllocCounter::note_allocation();
  if (size == 0) size = 1;
  for (;;) {
    if (void* p = std::malloc(size)) return p;  // NOLINT(cppcoreguidelines-no-malloc)
    const std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}

void* allocate_aligned(std::size_t size, std::align_val_t alignment) {
  incline::rt::AllocCounter::note_allocation();
  auto align = static_cast<std::size_t>(alignment);
  if (align < sizeof(void*)) align = sizeof(void*);
  if (size == 0) size = 1;
  const std::size_t rounded = (size + align - 1) / align * align;  // aligned_alloc's contract
  for (;;) {
    if (void* p = std::aligned_alloc(align, rounded)) return p;
    const std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}

void release(void* p) noexcept {
  if (p == nullptr) return;
  incline::rt::AllocCounter::note_free();
  std::free(p);  // NOLINT(cppcoreguidelines-no-malloc)
}

template <class F>
void* nothrow(F&& f) noexcept {
  try {
    return f();
  } catch (...) {
    return nullptr;
  }
}

}  // namespace

extern "C" bool incline_rt_alloc_hook_linked() noexcept {
  return true;
}

// NOLINTBEGIN(misc-new-delete-overloads)
void* operator new(std::size_t size) {
  return allocate(size);
}
void* operator new[](std::size_t size) {
  return allocate(size);
}
void* operator new(std::size_t size, const std::nothrow_t& /*tag*/) noexcept {
  return nothrow([&] { return allocate(size); });
}
void* operator new[](std::size_t size, const std::nothrow_t& /*tag*/) noexcept {
  return nothrow([&] { return allocate(size); });
}
void* operator new(std::size_t size, std::align_val_t al) {
  return allocate_aligned(size, al);
}
void* operator new[](std::size_t size, std::align_val_t al) {
  return allocate_aligned(size, al);
}
void* operator new(std::size_t size, std::align_val_t al, const std::nothrow_t& /*tag*/) noexcept {
  return nothrow([&] { return allocate_aligned(size, al); });
}
void* operator new[](std::size_t size, std::align_val_t al,
                     const std::nothrow_t& /*tag*/) noexcept {
  return nothrow([&] { return allocate_aligned(size, al); });
}

void operator delete(void* p) noexcept {
  release(p);
}
void operator delete[](void* p) noexcept {
  release(p);
}
void operator delete(void* p, const std::nothrow_t& /*tag*/) noexcept {
  release(p);
}
void operator delete[](void* p, const std::nothrow_t& /*tag*/) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t /*size*/) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t /*size*/) noexcept {
  release(p);
}
void operator delete(void* p, std::align_val_t /*al*/) noexcept {
  release(p);
}
void operator delete[](void* p, std::align_val_t /*al*/) noexcept {
  release(p);
}
void operator delete(void* p, std::size_t /*size*/, std::align_val_t /*al*/) noexcept {
  release(p);
}
void operator delete[](void* p, std::size_t /*size*/, std::align_val_t /*al*/) noexcept {
  release(p);
}
void operator delete(void* p, std::align_val_t /*al*/, const std::nothrow_t& /*tag*/) noexcept {
  release(p);
}
void operator delete[](void* p, std::align_val_t /*al*/, const std::nothrow_t& /*tag*/) noexcept {
  release(p);
}
// NOLINTEND(misc-new-delete-overloads)

#endif
