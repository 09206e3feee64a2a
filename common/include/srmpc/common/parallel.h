// The one parallel loop of the project: tbb::parallel_for over [begin, end) with grain 1, run in
// the caller's task arena. Besides the loop it tells ThreadSanitizer what TBB's own
// synchronisation guarantees: Debian's libtbb is not instrumented, so TSan cannot see that the
// caller's writes happen before the tasks and the tasks' writes before parallel_for returns. The
// annotations (release before the fork and at each task's end, acquire at each task's start and
// after the join) state exactly that and nothing more; they compile to nothing outside TSan.
#pragma once

#include <tbb/parallel_for.h>

#if defined(__SANITIZE_THREAD__)
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace srmpc {

namespace internal {
#if defined(__SANITIZE_THREAD__)
inline void TsanAcquire(void* sync) { __tsan_acquire(sync); }
inline void TsanRelease(void* sync) { __tsan_release(sync); }
#else
inline void TsanAcquire(void*) {}
inline void TsanRelease(void*) {}
#endif
}  // namespace internal

// body(i) for every i in [begin, end), in parallel; returns when all are done.
template <typename Index, typename Body>
void ParallelFor(Index begin, Index end, const Body& body) {
  char sync = 0;  // the address the annotations synchronise on
  internal::TsanRelease(&sync);
  tbb::parallel_for(begin, end, Index{1}, [&](Index i) {
    internal::TsanAcquire(&sync);
    body(i);
    internal::TsanRelease(&sync);
  });
  internal::TsanAcquire(&sync);
}

}  // namespace srmpc
