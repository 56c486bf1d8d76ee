#pragma once

namespace vireskill {

/// Base for interfaces: polymorphic, not copyable, not movable.
class Interface {
 public:
  Interface(const Interface&) = delete;
  Interface& operator=(const Interface&) = delete;
  virtual ~Interface() = default;

 protected:
  Interface() = default;
};

}  // namespace vireskill
