// An owning pointer with value semantics: copying the owner deep-copies the pointee. Lets
// the World hold an optional module (the frame) and stay copyable (benchmarks copy Worlds),
// while a scene without the module holds nothing but a null pointer.
#pragma once
#include <memory>

namespace pm2d {

template <class T>
class CopyablePtr {
 public:
  CopyablePtr() = default;
  CopyablePtr(std::unique_ptr<T> p) : p_(std::move(p)) {}  // NOLINT: implicit by design
  CopyablePtr(const CopyablePtr& o) : p_(o.p_ ? std::make_unique<T>(*o.p_) : nullptr) {}
  CopyablePtr(CopyablePtr&&) noexcept = default;
  CopyablePtr& operator=(const CopyablePtr& o) {
    if (this != &o) p_ = o.p_ ? std::make_unique<T>(*o.p_) : nullptr;
    return *this;
  }
  CopyablePtr& operator=(CopyablePtr&&) noexcept = default;
  T* get() const { return p_.get(); }
  T* operator->() const { return p_.get(); }
  T& operator*() const { return *p_; }
  explicit operator bool() const { return p_ != nullptr; }

 private:
  std::unique_ptr<T> p_;
};

}  // namespace pm2d
