// Deterministic parallel loops: work items are claimed dynamically, but every item writes
// only its own result slot, so the output never depends on the thread count.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace spt {

// Thread count for `requested` (0 = all cores).
inline int resolve_threads(int requested) {
    if (requested > 0) return requested;
    return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// Calls body(worker, i) for every i in [0, count); worker is in [0, threads). Items are
// handed out in blocks of `grain`. The first exception thrown by a body is rethrown.
template <class Body>
void parallel_for(std::size_t count, int threads, Body&& body, std::size_t grain = 1) {
    threads = std::max(1, std::min<int>(resolve_threads(threads),
                                        static_cast<int>((count + grain - 1) / std::max<std::size_t>(grain, 1))));
    if (threads <= 1) {
        for (std::size_t i = 0; i < count; ++i) body(0, i);
        return;
    }
    std::atomic<std::size_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    auto worker = [&](int w) {
        try {
            for (;;) {
                const std::size_t begin = next.fetch_add(grain);
                if (begin >= count) break;
                const std::size_t end = std::min(count, begin + grain);
                for (std::size_t i = begin; i < end; ++i) body(w, i);
            }
        } catch (...) {
            std::lock_guard lock(error_mutex);
            if (!error) error = std::current_exception();
            next.store(count);
        }
    };
    std::vector<std::thread> pool;
    for (int w = 1; w < threads; ++w) pool.emplace_back(worker, w);
    worker(0);
    for (auto& t : pool) t.join();
    if (error) std::rethrow_exception(error);
}

}  // namespace spt
