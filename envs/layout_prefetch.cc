#include "envs/layout_prefetch.h"

namespace socnav {

LayoutPrefetcher::LayoutPrefetcher(int slots, Builder build)
    : build_(std::move(build)), pending_(size_t(slots)) {
  worker_ = std::thread([this] { Work(); });
}

LayoutPrefetcher::~LayoutPrefetcher() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  work_cv_.notify_all();
  worker_.join();
}

void LayoutPrefetcher::Request(int slot, const std::string& spec) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    Pending& p = pending_.at(size_t(slot));
    if (p.spec == spec && (p.queued || p.building || p.ready)) return;
    p.spec = spec;
    p.ready = false;
    p.world = SceneWorld{};
    p.error = nullptr;
    // A slot being built finishes its old spec; Work sees the spec changed and requeues it.
    if (!p.queued && !p.building) {
      p.queued = true;
      queue_.push_back(slot);
    }
  }
  work_cv_.notify_one();
}

SceneWorld LayoutPrefetcher::Take(int slot, const std::string& spec) {
  {
    std::unique_lock<std::mutex> lock(mu_);
    Pending& p = pending_.at(size_t(slot));
    if (p.spec == spec && (p.queued || p.building || p.ready)) {
      ready_cv_.wait(lock, [&] { return p.ready || p.spec != spec; });
      if (p.spec == spec) {
        p.ready = false;
        p.spec.clear();
        ++prefetched_;
        if (p.error) std::rethrow_exception(std::exchange(p.error, nullptr));
        return std::exchange(p.world, SceneWorld{});
      }
    }
    ++built_on_take_;
  }
  return build_(spec);
}

void LayoutPrefetcher::Work() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    work_cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    const int slot = queue_.front();
    queue_.pop_front();
    Pending& p = pending_[size_t(slot)];
    p.queued = false;
    p.building = true;
    const std::string spec = p.spec;
    lock.unlock();
    SceneWorld world;
    std::exception_ptr error;
    try {
      world = build_(spec);
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    p.building = false;
    if (p.spec == spec) {
      p.world = std::move(world);
      p.error = error;
      p.ready = true;
    } else if (!p.spec.empty() && !p.queued) {
      p.queued = true;  // asked for another layout meanwhile
      queue_.push_back(slot);
    }
    ready_cv_.notify_all();
  }
}

int64_t LayoutPrefetcher::prefetched() const {
  std::lock_guard<std::mutex> lock(mu_);
  return prefetched_;
}

int64_t LayoutPrefetcher::built_on_take() const {
  std::lock_guard<std::mutex> lock(mu_);
  return built_on_take_;
}

}  // namespace socnav
