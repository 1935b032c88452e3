// A small LRU cache of built CharacterDeformers, keyed by character name and
// the stored version's content hash: meshing and factorizing a drawing costs
// about 100 ms, so repeated renders of one stored character skip it, and a
// replaced character (new hash) is never served from its old entry.
//
// Thread-safety: all methods are safe to call concurrently (one mutex; the
// values are immutable deformers shared with the renders using them, so an
// evicted entry lives on until its last render ends).
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>

#include "core/deform/deformer.h"

namespace toonstyle::service {

class DeformerCache {
 public:
  using Deformer = std::shared_ptr<const deform::CharacterDeformer>;

  // Keeps at most `capacity` (>= 1) deformers.
  explicit DeformerCache(int capacity);

  // The deformer for (name, content_hash), made most recently used; null on
  // a miss. Counts hits and misses.
  Deformer Get(const std::string& name, const std::string& content_hash);

  // Inserts or refreshes an entry, dropping the name's other versions and,
  // beyond capacity, the least recently used entries.
  void Put(const std::string& name, const std::string& content_hash, Deformer deformer);

  // Drops every version of `name` (after a delete).
  void Erase(const std::string& name);

  int size() const;
  int64_t hits() const;
  int64_t misses() const;

 private:
  struct Entry {
    std::string name;
    std::string content_hash;
    Deformer deformer;
  };
  const int capacity_;
  mutable std::mutex mu_;
  std::list<Entry> entries_;  // guarded by mu_; most recently used first
  int64_t hits_ = 0;          // guarded by mu_
  int64_t misses_ = 0;        // guarded by mu_
};

}  // namespace toonstyle::service
