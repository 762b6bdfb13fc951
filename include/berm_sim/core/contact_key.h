// The identity of a contact from one step to the next: the warm start
// (warm_start.h; Wang, Servin & Berglund 2016) finds a contact's impulses of
// the last step by it.
//
// One 64-bit word in three layouts, so that each list of contacts, generated
// in order, is in ascending key order (the warm start merges sorted lists):
//   particle pair a-b            a << 32 | b << 8               (b < 2^24)
//   particle on shape s          s << 40 | particle << 8 | sub  (s < 2^23)
//   shape pair s_a-s_b           1 << 63 | s_a << 32 | s_b << 8 | sub
// sub: the contact's index among the pair's points (a mesh or a box gives up
// to 8).
#pragma once

#include <cstdint>

namespace berm_sim {

class ContactKey {
 public:
  constexpr ContactKey() = default;

  static constexpr ContactKey particlePair(std::uint32_t a, std::uint32_t b) {
    return ContactKey((std::uint64_t(a) << 32) | (std::uint64_t(b) << 8));
  }
  static constexpr ContactKey particleShape(std::uint32_t shape, std::uint32_t particle, int sub) {
    return ContactKey((std::uint64_t(shape) << 40) | (std::uint64_t(particle) << 8) | std::uint64_t(sub));
  }
  static constexpr ContactKey shapePair(std::uint32_t shape_a, std::uint32_t shape_b, int sub) {
    return ContactKey((1ull << 63) | (std::uint64_t(shape_a) << 32) | (std::uint64_t(shape_b) << 8) |
                      std::uint64_t(sub));
  }

  constexpr std::uint64_t bits() const { return bits_; }
  constexpr bool isShapePair() const { return (bits_ >> 63) != 0; }
  /// Particle pair: its particles a and b.
  constexpr std::uint32_t pairFirst() const { return static_cast<std::uint32_t>(bits_ >> 32); }
  constexpr std::uint32_t pairSecond() const { return static_cast<std::uint32_t>((bits_ >> 8) & 0xFFFFFFu); }
  /// Particle on a shape: the shape and the particle.
  constexpr std::uint32_t shape() const { return static_cast<std::uint32_t>(bits_ >> 40); }
  constexpr std::uint32_t shapeParticle() const { return static_cast<std::uint32_t>((bits_ >> 8) & 0xFFFFFFFFu); }

  friend constexpr bool operator<(ContactKey x, ContactKey y) { return x.bits_ < y.bits_; }
  friend constexpr bool operator==(ContactKey x, ContactKey y) { return x.bits_ == y.bits_; }
  friend constexpr bool operator!=(ContactKey x, ContactKey y) { return x.bits_ != y.bits_; }

 private:
  explicit constexpr ContactKey(std::uint64_t bits) : bits_(bits) {}
  std::uint64_t bits_ = 0;
};

}  // namespace berm_sim
