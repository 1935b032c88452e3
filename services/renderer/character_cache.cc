#include "services/renderer/character_cache.h"

#include <algorithm>

namespace toonstyle::service {

DeformerCache::DeformerCache(int capacity) : capacity_(std::max(1, capacity)) {}

DeformerCache::Deformer DeformerCache::Get(const std::string& name,
                                           const std::string& content_hash) {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->name == name && it->content_hash == content_hash) {
      entries_.splice(entries_.begin(), entries_, it);
      ++hits_;
      return entries_.front().deformer;
    }
  }
  ++misses_;
  return nullptr;
}

void DeformerCache::Put(const std::string& name, const std::string& content_hash,
                        Deformer deformer) {
  std::lock_guard<std::mutex> lock(mu_);
  entries_.remove_if([&](const Entry& e) { return e.name == name; });
  entries_.push_front(Entry{name, content_hash, std::move(deformer)});
  while (static_cast<int>(entries_.size()) > capacity_) entries_.pop_back();
}

void DeformerCache::Erase(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  entries_.remove_if([&](const Entry& e) { return e.name == name; });
}

int DeformerCache::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(entries_.size());
}

int64_t DeformerCache::hits() const {
  std::lock_guard<std::mutex> lock(mu_);
  return hits_;
}

int64_t DeformerCache::misses() const {
  std::lock_guard<std::mutex> lock(mu_);
  return misses_;
}

}  // namespace toonstyle::service
