#pragma once
// A fixed set of worker threads that run one function over shards 0..n-1 and wait for all of
// them: the SAC update splits its batch into one shard per learner thread. Shard 0 runs on the
// calling thread. Workers sleep on a condition variable between calls (they never spin, so
// collection gets the cores while the learner waits). Not reentrant; one caller at a time.
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace socnav {

class ShardPool {
 public:
  explicit ShardPool(int shards);
  ~ShardPool();
  ShardPool(const ShardPool&) = delete;
  ShardPool& operator=(const ShardPool&) = delete;

  int shards() const { return shards_; }
  // fn(s) for every s in [0, shards()); returns when all are done. The first exception thrown
  // by any shard is rethrown here, after every shard has finished.
  void Run(const std::function<void(int)>& fn);

 private:
  void Work(int shard);

  int shards_;
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable start_, done_;
  const std::function<void(int)>* fn_ = nullptr;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool quit_ = false;
  std::exception_ptr error_;
};

}  // namespace socnav
