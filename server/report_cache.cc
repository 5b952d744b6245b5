#include "server/report_cache.h"

#include <iterator>

namespace vigil::server {

const ReportCache::Entry* ReportCache::Find(const Key& key) {
  auto it = index_.find(key);
  if (it == index_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return &it->second->second;
}

void ReportCache::Put(const Key& key, Entry entry) {
  if (auto it = index_.find(key); it != index_.end()) Erase(it->second);
  const std::size_t cost = Cost(entry);
  if (cost > budget_) return;  // would evict everything and still not fit
  lru_.emplace_front(key, std::move(entry));
  index_.emplace(key, lru_.begin());
  bytes_ += cost;
  while (bytes_ > budget_ && !lru_.empty()) Erase(std::prev(lru_.end()));
}

void ReportCache::Erase(List::iterator it) {
  bytes_ -= Cost(it->second);
  index_.erase(it->first);
  lru_.erase(it);
}

}  // namespace vigil::server
