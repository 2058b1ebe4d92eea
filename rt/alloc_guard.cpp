#include "rt/alloc_guard.h"

// Defined (strong) by rt/alloc_hook.cpp when incline_rt_alloc_hook is linked; otherwise the
// weak reference resolves to null.
extern "C" [[gnu::weak]] bool incline_rt_alloc_hook_linked() noexcept;

namespace incline::rt {

namespace {
// Constant-initialised so reading it from inside operator new needs no TLS init guard.
constinit thread_local AllocCounter* t_counter = nullptr;
}  // namespace

void AllocCounter::attach_current_thread() noexcept {
  t_counter = this;
}
void AllocCounter::detach_current_thread() noexcept {
  t_counter = nullptr;
}
AllocCounter* AllocCounter::current() noexcept {
  return t_counter;
}

bool AllocCounter::hook_installed() noexcept {
  return incline_rt_alloc_hook_linked != nullptr && incline_rt_alloc_hook_linked();
}

void AllocCounter::note_allocation() noexcept {
  if (auto* c = t_counter) c->allocations_.fetch_add(1, std::memory_order_relaxed);
}
void AllocCounter::note_free() noexcept {
  if (auto* c = t_counter) c->frees_.fetch_add(1, std::memory_order_relaxed);
}

AllocScope::~AllocScope() {
  if (previous_ != nullptr) {
    previous_->attach_current_thread();
  } else {
    AllocCounter::detach_current_thread();
  }
}

}  // namespace incline::rt
